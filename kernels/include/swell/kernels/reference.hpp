#pragma once
// The oracle: the contact law written plainly from model.md, one contact at a time, with Eigen
// 3-vectors and ordinary ifs. Slow on purpose; every faster kernel is tested against it.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>

#include "swell/kernels/arrays.hpp"
#include "swell/kernels/params.hpp"

namespace swell::kernels::reference {

using Vec3 = Eigen::Vector3d;

struct Body {
  Vec3 velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
  double radius = 0.0;
};

struct History {
  double max_overlap = 0.0;
  Vec3 sliding_spring = Vec3::Zero();
  Vec3 rolling_spring = Vec3::Zero();
  Vec3 torsion_spring = Vec3::Zero();
};

struct Result {
  bool touching = false;
  double overlap = 0.0;
  double normal_force = 0.0;          // f_n (N7)
  double coulomb_normal_force = 0.0;  // F_N (S3)
  Vec3 force_i = Vec3::Zero();        // on i; on j: -force_i
  Vec3 torque_i = Vec3::Zero();
  Vec3 torque_j = Vec3::Zero();
  Vec3 sliding_force = Vec3::Zero();  // f_t, f_r, f_o of S4-S6
  Vec3 rolling_force = Vec3::Zero();
  Vec3 torsion_force = Vec3::Zero();
  Vec3 sliding_velocity = Vec3::Zero();  // v_t, v_r, v_o of K2-K4
  Vec3 rolling_velocity = Vec3::Zero();
  Vec3 torsion_velocity = Vec3::Zero();
  bool sliding = false, rolling_limit = false, torsion_limit = false;
  unsigned char flags = 0;
};

// branch = r_i - r_j (minimum image). Updates the history (reset when apart, N8).
Result contact(const Body& i, const Body& j, const Vec3& branch, History& history,
               const ContactParams& params, double dt);

// Per-contact stress contribution r_ij (x) F_ij of P1 (not divided by the volume).
Eigen::Matrix3d stress_contribution(const Vec3& branch, const Vec3& force_i);

// The reference applied to pairs [begin, end) of array data (minimum image in a cube of side
// box_length). Used by --kernel reference and as the oracle of the batch kernels.
void contact_loop(const ParticleView& particles, const PairView& pairs, const HistoryView& history,
                  const PairResultView& results, std::size_t begin, std::size_t end,
                  double box_length, const ContactParams& params, double dt);

// Sum of r_ij (x) F_ij over pairs [begin, end), row-major 3x3 added into sum9.
void stress_sum(const ParticleView& particles, const PairView& pairs, const PairResultView& results,
                std::size_t begin, std::size_t end, double box_length, double* sum9);
// The same over the pairs list[0..count), in that order.
void stress_sum_listed(const ParticleView& particles, const PairView& pairs, const PairResultView& results,
                       const std::int32_t* list, std::size_t count, double box_length, double* sum9);

}  // namespace swell::kernels::reference

#pragma once
// Particles as a structure of arrays. Positions are not wrapped into the box: the minimum image
// is taken for every branch vector, the cell list wraps when it bins, and the distance from the
// lattice site (G2) is simply position - site. The persistent id survives re-ordering.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "swell/engine/aligned.hpp"
#include "swell/kernels/arrays.hpp"

namespace swell {

struct Particles {
  aligned_vector<double> x, y, z;
  aligned_vector<double> vx, vy, vz;
  aligned_vector<double> wx, wy, wz;
  aligned_vector<double> fx, fy, fz;
  aligned_vector<double> tx, ty, tz;  // torques
  aligned_vector<double> radius, mass, inv_mass, inv_inertia;
  aligned_vector<std::int32_t> id;

  std::size_t size() const { return id.size(); }
  void resize(std::size_t n);
  kernels::ParticleView view() const;
  // new[k] = old[order[k]] for every array.
  void permute(const std::vector<std::int32_t>& order);
  // The index of each id (ids are 0..n-1): sums over the particles in this order do not depend
  // on how they are ordered in memory.
  std::vector<std::size_t> index_by_id() const;
  // The first particle (in memory order) that no step may start from: its id outside 0..n-1 or
  // taken before, or its radius, mass, inv_mass or inv_inertia not finite and positive. Positions
  // and velocities are the step's to check. Checked by the checkpoint reader and by Simulation
  // for particles a caller wrote.
  struct BadParticle {
    std::size_t index;
    const char* property;  // "id", "radius", "mass", "inv_mass" or "inv_inertia"
    double value;
    // The id is outside 0..n-1 or taken before; otherwise `property` is not finite and positive.
    bool bad_id() const { return std::string_view(property) == "id"; }
  };
  std::optional<BadParticle> first_bad_particle() const;
  double smallest_radius() const;  // 0 for no particle
  // Sets radius, mass and inverse inertia of particle k from its radius (model.md section 0).
  void set_radius(std::size_t k, double r, double density);
  // inv_mass = 1 / mass and inv_inertia from mass and radius, for every particle (the time step
  // scales them by the growth factor instead).
  void resync_inverses();
  void resync_inverses(std::size_t begin, std::size_t end);  // particles [begin, end) only
  // 1 / I of a solid sphere of mass m and radius r (I = 0.4 m r^2), as every copy computes it.
  static double inverse_inertia(double m, double r) { return 1.0 / (0.4 * m * r * r); }
};

}  // namespace swell

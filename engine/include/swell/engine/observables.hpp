#pragma once
// One sample of the time series (model.md P1-P3, G5).
#include <array>
#include <cstdint>

namespace swell {

enum class Phase : std::int32_t { Mixing = 0, Growth = 1, Relaxation = 2, Done = 3 };
const char* phase_name(Phase phase);

struct Sample {
  double time = 0.0;
  std::int64_t step = 0;
  Phase phase = Phase::Growth;
  double radius = 0.0;             // mean radius
  double volume_fraction = 0.0;    // nu
  double void_ratio = 0.0;         // e = 1/nu - 1
  std::array<double, 9> stress{};  // sigma, row-major, static + kinetic (P1)
  std::array<double, 9> stress_static{};
  std::array<double, 9> stress_kinetic{};
  double pressure = 0.0, pressure_static = 0.0, pressure_kinetic = 0.0;  // P2
  double pressure_dimensionless = 0.0;                                    // P3
  std::int64_t contacts = 0;                 // N_c
  double coordination = 0.0;                 // Z
  double coordination_nonrattler = 0.0;      // Z*
  std::int64_t nonrattlers = 0;              // N*
  double kinetic_energy = 0.0, rotational_energy = 0.0;
  double overlap_mean = 0.0, overlap_max = 0.0;  // delta / d_ij over contacts
  double fraction_sliding = 0.0, fraction_rolling_limit = 0.0, fraction_torsion_limit = 0.0;
  double fraction_adhesive = 0.0;
  double displacement_rms = 0.0;  // from the lattice sites, in lattice spacings (G2)
  double dt = 0.0;
};

}  // namespace swell

#pragma once
// Bit-for-bit comparison of two particle sets in the same memory order (runs that rebuild and
// re-order at the same steps): every array a step reads or writes, and the ids; and of two
// samples, every field.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "swell/engine/observables.hpp"
#include "swell/engine/particles.hpp"

namespace swell_test {

using swell::Particles;
// Every array a step reads or writes.
inline constexpr swell::aligned_vector<double> Particles::*kStepFields[] = {
    &Particles::x,  &Particles::y,  &Particles::z,  &Particles::vx,     &Particles::vy,       &Particles::vz,
    &Particles::wx, &Particles::wy, &Particles::wz, &Particles::fx,     &Particles::fy,       &Particles::fz,
    &Particles::tx, &Particles::ty, &Particles::tz, &Particles::radius, &Particles::inv_mass, &Particles::inv_inertia};

inline void expect_bitwise_same(const swell::Particles& p, const swell::Particles& q) {
  ASSERT_EQ(p.size(), q.size());
  for (auto field : kStepFields)
    for (std::size_t k = 0; k < p.size(); ++k)
      ASSERT_EQ(std::memcmp(&(p.*field)[k], &(q.*field)[k], sizeof(double)), 0) << "particle " << k;
  for (std::size_t k = 0; k < p.size(); ++k) ASSERT_EQ(p.id[k], q.id[k]);
}

// The same for two particle sets in any memory order, particle by particle by id.
inline void expect_bitwise_same_by_id(const swell::Particles& p, const swell::Particles& q) {
  ASSERT_EQ(p.size(), q.size());
  const std::vector<std::size_t> p_at = p.index_by_id(), q_at = q.index_by_id();
  for (auto field : kStepFields)
    for (std::size_t id = 0; id < p.size(); ++id)
      ASSERT_EQ(std::memcmp(&(p.*field)[p_at[id]], &(q.*field)[q_at[id]], sizeof(double)), 0) << "particle id " << id;
}

inline void expect_same_sample(const swell::Sample& a, const swell::Sample& b) {
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.volume_fraction, b.volume_fraction);
  EXPECT_EQ(a.void_ratio, b.void_ratio);
  EXPECT_EQ(a.stress, b.stress);
  EXPECT_EQ(a.stress_static, b.stress_static);
  EXPECT_EQ(a.stress_kinetic, b.stress_kinetic);
  EXPECT_EQ(a.pressure, b.pressure);
  EXPECT_EQ(a.pressure_static, b.pressure_static);
  EXPECT_EQ(a.pressure_kinetic, b.pressure_kinetic);
  EXPECT_EQ(a.pressure_dimensionless, b.pressure_dimensionless);
  EXPECT_EQ(a.contacts, b.contacts);
  EXPECT_EQ(a.coordination, b.coordination);
  EXPECT_EQ(a.coordination_nonrattler, b.coordination_nonrattler);
  EXPECT_EQ(a.nonrattlers, b.nonrattlers);
  EXPECT_EQ(a.kinetic_energy, b.kinetic_energy);
  EXPECT_EQ(a.rotational_energy, b.rotational_energy);
  EXPECT_EQ(a.overlap_mean, b.overlap_mean);
  EXPECT_EQ(a.overlap_max, b.overlap_max);
  EXPECT_EQ(a.fraction_sliding, b.fraction_sliding);
  EXPECT_EQ(a.fraction_rolling_limit, b.fraction_rolling_limit);
  EXPECT_EQ(a.fraction_torsion_limit, b.fraction_torsion_limit);
  EXPECT_EQ(a.fraction_adhesive, b.fraction_adhesive);
  EXPECT_EQ(a.displacement_rms, b.displacement_rms);
  EXPECT_EQ(a.dt, b.dt);
}

}  // namespace swell_test

#pragma once
// Bit-for-bit comparison of two particle sets in the same memory order (runs that rebuild and
// re-order at the same steps): every array a step reads or writes, and the ids.
#include <gtest/gtest.h>

#include <cstring>

#include "swell/engine/particles.hpp"

namespace swell_test {

inline void expect_bitwise_same(const swell::Particles& p, const swell::Particles& q) {
  using swell::Particles;
  ASSERT_EQ(p.size(), q.size());
  for (auto field : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy, &Particles::vz,
                     &Particles::wx, &Particles::wy, &Particles::wz, &Particles::fx, &Particles::fy, &Particles::fz,
                     &Particles::tx, &Particles::ty, &Particles::tz, &Particles::radius, &Particles::inv_mass,
                     &Particles::inv_inertia})
    for (std::size_t k = 0; k < p.size(); ++k)
      ASSERT_EQ(std::memcmp(&(p.*field)[k], &(q.*field)[k], sizeof(double)), 0) << "particle " << k;
  for (std::size_t k = 0; k < p.size(); ++k) ASSERT_EQ(p.id[k], q.id[k]);
}

}  // namespace swell_test

// The particles kept in the kernel's rows (Simulation::set_particle_rows) change no bit: a growth
// run with the rows and the same run in the arrays end in the same state, step for step.
#include <gtest/gtest.h>

#include <cstring>

#include "particles_compare.hpp"
#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"

namespace {

using swell::Config;
using swell::Particles;
using swell::Simulation;
using swell_test::expect_bitwise_same;
using swell_test::expect_same_sample;

// N = 216 from the gas to nu = 0.62 in about 50,000 steps: the pair lists cross n/4 candidates
// (where the rows begin), are rebuilt and re-ordered many times, and the inverse masses are
// recomputed every 256 steps.
Config growth() {
  return swell::parse_config("", {"system.n_per_side=6", "system.box_length=0.0125", "growth.rate=2.0",
                                  "growth.target_volume_fraction=0.62", "sliding.mu=0.3"});
}

constexpr std::int64_t kStepCap = 500000;  // ten times what the run takes

void expect_same_masses(const Particles& a, const Particles& b) {
  for (std::size_t k = 0; k < a.size(); ++k)
    ASSERT_EQ(std::memcmp(&a.mass[k], &b.mass[k], sizeof(double)), 0) << "particle " << k;
}

TEST(ParticleRows, GrowthRunIsBitwiseTheSameInRowsAndInArrays) {
  const Config c = growth();
  Simulation rows(c), arrays(c);
  arrays.set_particle_rows(false);
  // advance() in pieces of a few hundred steps: the second half kicks are fused into the next
  // first half within a piece, and each piece ends with the arrays brought up to date.
  while (!rows.finished()) {
    ASSERT_LT(rows.step_count(), kStepCap) << "the run does not finish";
    rows.advance(337);
    arrays.advance(337);
    ASSERT_EQ(rows.step_count(), arrays.step_count());
    expect_bitwise_same(rows.particles(), arrays.particles());
    expect_same_masses(rows.particles(), arrays.particles());
    if (::testing::Test::HasFatalFailure()) return;
  }
  ASSERT_TRUE(arrays.finished());
  EXPECT_EQ(arrays.row_steps(), 0);
  // Most of the run must have been in rows, or nothing was tested.
  EXPECT_GT(rows.row_steps(), rows.step_count() / 2);
  EXPECT_LT(rows.row_steps(), rows.step_count()) << "the dilute start has fewer than n/4 candidates";
  ASSERT_GT(rows.sample().coordination, 4.0);
  expect_same_sample(rows.sample(), arrays.sample());
  const swell::SimulationState a = rows.export_state(), b = arrays.export_state();
  EXPECT_EQ(a.pairs.keys, b.pairs.keys);
  for (auto field : {&swell::ContactTable::max_overlap, &swell::ContactTable::slide_x, &swell::ContactTable::roll_y,
                     &swell::ContactTable::twist_z})
    EXPECT_EQ(a.history.*field, b.history.*field);
}

TEST(ParticleRows, SingleStepsGiveTheStepsOfAdvance) {
  // step() brings the arrays up to date after every step; advance() only at its end.
  const Config c = growth();
  Simulation stepped(c), advanced(c);
  for (int k = 0; k < 20000; ++k) stepped.step();
  advanced.advance(20000);
  ASSERT_GT(stepped.row_steps(), 0);
  EXPECT_EQ(stepped.row_steps(), advanced.row_steps());
  expect_bitwise_same(stepped.particles(), advanced.particles());
  expect_same_masses(stepped.particles(), advanced.particles());
}

}  // namespace

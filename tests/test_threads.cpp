// Threads: results bitwise the same for one and two threads. Each step of these runs forks two
// threads for a packing of 216 particles, so a step costs mostly its synchronisation. Run two
// at once on two cores (ctest -j2), with libgomp's spinning waits, they exceeded CI's 30-min
// timeout at 204k steps per run (20-50 s here); they now grow four times faster and run alone
// with sleeping waits (THREADED in CMakeLists.txt).
#include <gtest/gtest.h>

#include <cstring>

#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"
#include "particles_compare.hpp"

using namespace swell;
using swell_test::expect_bitwise_same;
using swell_test::expect_bitwise_same_by_id;
using swell_test::expect_same_sample;

namespace {

// N = 216 grown fast to nu = 0.62: 50,909 steps (swell run with these settings), Z about 5.5.
Config small_fast_growth() {
  return parse_config("", {"system.n_per_side=6", "system.box_length=0.0125", "growth.rate=2.0",
                           "growth.target_volume_fraction=0.62", "sliding.mu=0.3"});
}

// Ten times the steps the run takes: a run that does not finish fails instead of timing out.
constexpr std::int64_t kStepCap = 509090;

void run_to_end(Simulation& s) {
  while (!s.finished()) {
    ASSERT_LT(s.step_count(), kStepCap) << "the run does not finish";
    s.step();
  }
}

}  // namespace

TEST(Threads, OneAndTwoThreadsGiveBitwiseIdenticalRuns) {
  const Config c = small_fast_growth();
  Simulation one(c), two(c);
  // Split every pair list in two parts (the default splits only from kSplitPairs pairs, more
  // than this packing has), so that every step with pairs runs on two threads.
  one.set_split_pairs(0);
  two.set_split_pairs(0);
  one.set_threads(1);
  two.set_threads(2);
  while (!one.finished()) {
    ASSERT_LT(one.step_count(), kStepCap) << "the run does not finish";
    one.step();
    two.step();
  }
  ASSERT_TRUE(two.finished());
  ASSERT_GT(one.sample().coordination, 4.0);
  expect_bitwise_same(one.particles(), two.particles());
  const Sample sa = one.sample(), sb = two.sample();
  EXPECT_EQ(std::memcmp(&sa.pressure, &sb.pressure, sizeof(double)), 0);
  EXPECT_EQ(sa.contacts, sb.contacts);
}

TEST(Threads, SplitRunContinuedFromItsExportedStateIsBitwiseTheSame) {
  // The second part's sums are zero between steps, so the exported state (what a checkpoint
  // holds) is all a split run needs to continue: on two threads, restored after half the run,
  // continued on one thread, it must end bitwise where the uninterrupted run ends.
  const Config c = small_fast_growth();
  Simulation whole(c), first(c);
  for (Simulation* s : {&whole, &first}) s->set_split_pairs(0), s->set_threads(2);
  while (first.volume_fraction() < 0.45) {
    ASSERT_LT(first.step_count(), kStepCap) << "the run does not reach nu = 0.45";
    first.step();
  }
  Simulation rest = Simulation::from_state(c, first.kernel(), first.export_state());
  rest.set_split_pairs(0);
  rest.set_threads(1);
  run_to_end(whole);
  run_to_end(rest);
  ASSERT_EQ(whole.step_count(), rest.step_count());
  ASSERT_GT(whole.sample().coordination, 4.0);
  expect_bitwise_same(whole.particles(), rest.particles());
}

TEST(Threads, FusedKicksOnTwoThreadsGiveTheStepsOfOneThread) {
  // Simulation::advance on two threads (each thread fuses its share of the particles' kicks)
  // against step() on one, compared after every chunk of 97 steps.
  const Config c = small_fast_growth();
  Simulation single(c), fused(c);
  for (Simulation* s : {&single, &fused}) s->set_split_pairs(0);
  fused.set_threads(2);
  while (!fused.finished()) {
    ASSERT_LT(fused.step_count(), kStepCap) << "the run does not finish";
    fused.advance(97);
    while (single.step_count() < fused.step_count()) single.step();
    expect_bitwise_same(single.particles(), fused.particles());
    if (HasFatalFailure()) return;
  }
  ASSERT_TRUE(single.finished());
  ASSERT_GT(single.sample().coordination, 4.0);
  const Sample sa = single.sample(), sb = fused.sample();
  EXPECT_EQ(std::memcmp(&sa.pressure, &sb.pressure, sizeof(double)), 0);
}

TEST(Threads, OwnerSplitGivesTheBitsOfOneThreadWhereverItSplits) {
  // Below kSplitPairs pairs two threads take the owner split (each its own particles' rows, its
  // first particles' pairs), whose sums add in the order of one thread's. Forced on, with thread
  // 0's share of the work fixed at 0.3 and 0.7 (so the split falls elsewhere), and as chosen by
  // the measured step times (which switches between the modes at rebuilds), every chunk of 97
  // fused steps must end bitwise where one thread's does; the particles are kept in id order on
  // two threads and in cell order on one, so they are compared by id.
  const Config c = small_fast_growth();
  Simulation one(c), low(c), high(c), measured(c);
  low.set_threads(2), high.set_threads(2), measured.set_threads(2);
  low.set_owner_split(Simulation::OwnerSplit::Always, 0.3);
  high.set_owner_split(Simulation::OwnerSplit::Always, 0.7);
  while (!one.finished()) {
    ASSERT_LT(one.step_count(), kStepCap) << "the run does not finish";
    one.advance(97);
    for (Simulation* s : {&low, &high, &measured}) {
      s->advance(97);
      ASSERT_EQ(s->step_count(), one.step_count());
      expect_bitwise_same_by_id(one.particles(), s->particles());
      if (HasFatalFailure()) return;
    }
  }
  ASSERT_GT(one.sample().coordination, 4.0);
  // Most steps had enough pairs for the rows (from n/4 of them) and so for the split.
  EXPECT_GT(low.owner_steps(), one.step_count() / 2);
  EXPECT_GT(high.owner_steps(), one.step_count() / 2);
  for (Simulation* s : {&low, &high, &measured}) expect_same_sample(one.sample(), s->sample());
}

TEST(Threads, OwnerSplitRunContinuedFromItsExportedStateIsBitwiseTheSame) {
  // A state exported from an owner-split run (what a checkpoint holds), continued on two threads
  // split again, must end bitwise where the uninterrupted run ends.
  const Config c = small_fast_growth();
  Simulation whole(c), first(c);
  for (Simulation* s : {&whole, &first}) s->set_threads(2), s->set_owner_split(Simulation::OwnerSplit::Always);
  while (first.volume_fraction() < 0.45) {
    ASSERT_LT(first.step_count(), kStepCap) << "the run does not reach nu = 0.45";
    first.advance(97);
  }
  ASSERT_GT(first.owner_steps(), 0);
  Simulation rest = Simulation::from_state(c, first.kernel(), first.export_state());
  rest.set_threads(2);
  rest.set_owner_split(Simulation::OwnerSplit::Always);
  while (whole.step_count() < first.step_count()) whole.advance(first.step_count() - whole.step_count());
  while (!whole.finished()) whole.advance(97);
  while (!rest.finished()) rest.advance(97);
  ASSERT_EQ(whole.step_count(), rest.step_count());
  ASSERT_GT(rest.owner_steps(), 0);
  expect_bitwise_same_by_id(whole.particles(), rest.particles());
}

// Pairs in contact stored first (PairList::arrange): the storage order the kernel walks changes,
// the key order every sum walks does not, so no result may change by a bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include "particles_compare.hpp"
#include "swell/engine/config.hpp"
#include "swell/engine/pair_list.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/kernels/packed.hpp"
#include "swell/kernels/touching_list.hpp"

using namespace swell;
using swell_test::expect_bitwise_same;

namespace {

Particles random_particles(std::mt19937_64& rng, std::size_t n) {
  Particles p;
  p.resize(n);
  std::uniform_real_distribution<double> pos(0.0, 1.0), rad(0.03, 0.06);
  for (std::size_t k = 0; k < n; ++k) {
    p.x[k] = pos(rng), p.y[k] = pos(rng), p.z[k] = pos(rng);
    p.set_radius(k, rad(rng), 2000.0);
    p.id[k] = static_cast<std::int32_t>(n - 1 - k);  // memory order is not id order
  }
  return p;
}

// N = 216 grown fast to nu = 0.62 (as in test_threads.cpp): from nu = 0.3 on, most candidate
// pairs are apart, and contacts form and break between filters.
Config loose_growth() {
  return parse_config("", {"system.n_per_side=6", "system.box_length=0.0125", "growth.rate=2.0",
                           "growth.target_volume_fraction=0.62", "sliding.mu=0.3"});
}

constexpr std::int64_t kStepCap = 509090;  // ten times what the run takes

// Whether the stored order differs from the key order (some pair moved by arrange()).
bool rearranged(const PairList& pairs) {
  const auto& by_key = pairs.by_key();
  for (std::size_t k = 0; k < by_key.size(); ++k)
    if (by_key[k] != static_cast<std::int32_t>(k)) return true;
  return false;
}

// Steps both runs, `first` arranged and `keyed` not, to the end of the growth; returns the
// number of steps after which first's pairs were stored out of key order.
std::int64_t run_side_by_side(Simulation& first, Simulation& keyed) {
  std::int64_t steps_rearranged = 0;
  while (!first.finished()) {
    if (first.step_count() >= kStepCap) {
      ADD_FAILURE() << "the run does not finish";
      break;
    }
    first.step();
    keyed.step();
    steps_rearranged += rearranged(first.pairs()) ? 1 : 0;
    if (!keyed.pairs().by_key().empty()) {
      ADD_FAILURE() << "the run without the arrangement was arranged";
      break;
    }
  }
  return steps_rearranged;
}

// The same particles by id, bit for bit, whatever their memory order (a filter at another step
// may rebuild from cells and re-order the particles then).
void expect_bitwise_same_by_id(const Particles& a, const Particles& b) {
  ASSERT_EQ(a.size(), b.size());
  std::vector<std::size_t> in_b(b.size());
  for (std::size_t k = 0; k < b.size(); ++k) in_b[static_cast<std::size_t>(b.id[k])] = k;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::size_t q = in_b[static_cast<std::size_t>(a.id[k])];
    for (auto field : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy, &Particles::vz,
                       &Particles::wx, &Particles::wy, &Particles::wz, &Particles::fx, &Particles::tz, &Particles::radius})
      ASSERT_EQ(std::memcmp(&(a.*field)[k], &(b.*field)[q], sizeof(double)), 0) << "particle id " << a.id[k];
  }
}

void expect_same_samples(const Simulation& a, const Simulation& b) {
  const Sample sa = a.sample(), sb = b.sample();
  EXPECT_EQ(std::memcmp(sa.stress.data(), sb.stress.data(), sizeof(double) * 9), 0);
  EXPECT_EQ(std::memcmp(&sa.pressure, &sb.pressure, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&sa.overlap_mean, &sb.overlap_mean, sizeof(double)), 0);
  EXPECT_EQ(sa.contacts, sb.contacts);
  EXPECT_EQ(sa.nonrattlers, sb.nonrattlers);
}

}  // namespace

TEST(PairListArrange, StoresEachPartsFrontFirstAndEachGroupInKeyOrder) {
  std::mt19937_64 rng(11);
  const Particles p = random_particles(rng, 300);
  PairList list;
  list.build(p, 1.0, 0.02);
  const std::size_t m = list.size();
  ASSERT_GT(m, 100u);
  const std::vector<std::uint64_t> keys = list.keys();  // key order
  const PairList::State before = list.export_state();
  std::vector<std::uint8_t> front(m);
  std::bernoulli_distribution coin(0.3);
  for (auto& f : front) f = coin(rng) ? 1 : 0;
  const std::size_t boundary = 8 * (m / 16);
  list.arrange(front, boundary);
  ASSERT_TRUE(rearranged(list));
  ASSERT_EQ(list.size(), m);
  const auto& stored = list.keys();
  const auto& by_key = list.by_key();
  const auto& rank = list.key_rank();
  for (std::size_t k = 0; k < m; ++k) {
    const auto slot = static_cast<std::size_t>(by_key[k]);
    ASSERT_EQ(stored[slot], keys[k]) << "by_key lists the slots in key order";
    ASSERT_EQ(rank[slot], static_cast<std::int32_t>(k));
    ASSERT_EQ(slot < boundary, k < boundary) << "each part keeps its own pairs";
    const std::size_t begin = k < boundary ? 0 : boundary;
    const std::size_t split = list.front_end(k < boundary ? 0 : 1);
    ASSERT_EQ(slot < split, front[k] != 0) << "the part's front holds exactly its flagged pairs";
    ASSERT_GE(slot, begin);
    ASSERT_EQ(list.find(keys[k]), slot);
    const auto i = static_cast<std::size_t>(list.first()[slot]), j = static_cast<std::size_t>(list.second()[slot]);
    ASSERT_EQ(pair_key(static_cast<std::int32_t>(p.id[i]), static_cast<std::int32_t>(p.id[j])), keys[k]);
  }
  for (std::size_t q = 1; q < m; ++q) {  // within a group, slots follow the key order
    if (q != boundary && q != list.front_end(0) && q != list.front_end(1)) {
      ASSERT_LT(stored[q - 1], stored[q]) << "slot " << q;
    }
  }
  EXPECT_EQ(list.find(keys.back() + 1), m) << "a key not in the list";
  const PairList::State after = list.export_state();
  EXPECT_EQ(after.keys, before.keys) << "exported in key order";
  EXPECT_EQ(after.first, before.first);
  EXPECT_EQ(after.second, before.second);
}

// The kernel's row offsets the pair list keeps (PairView::i_row, j_row) follow its pairs through
// a filter and an arrangement; a built list (the neighbour list) gives none, so that a kernel
// computes them itself rather than read stale ones.
TEST(PairListView, KeepsThePackedRowsOfItsPairs) {
  std::mt19937_64 rng(12);
  const Particles p = random_particles(rng, 300);
  PairList wide, list;
  wide.build(p, 1.0, 0.04);
  EXPECT_EQ(wide.view().i_row, nullptr);
  EXPECT_EQ(wide.view().j_row, nullptr);
  list.filter(wide, p, 1.0, 0.02);
  const std::size_t m = list.size();
  ASSERT_GT(m, 100u);
  ASSERT_LT(m, wide.size());
  auto expect_rows = [&](const char* when) {
    const kernels::PairView v = list.view();
    ASSERT_NE(v.i_row, nullptr) << when;
    ASSERT_NE(v.j_row, nullptr) << when;
    const auto stride = static_cast<std::int32_t>(kernels::kPackedStride);
    for (std::size_t q = 0; q < m; ++q) {
      ASSERT_EQ(v.i_row[q], stride * v.i[q]) << when << ", slot " << q;
      ASSERT_EQ(v.j_row[q], stride * v.j[q]) << when << ", slot " << q;
    }
  };
  expect_rows("filtered");
  std::vector<std::uint8_t> front(m);
  std::bernoulli_distribution coin(0.3);
  for (auto& f : front) f = coin(rng) ? 1 : 0;
  list.arrange(front, m);
  ASSERT_TRUE(rearranged(list));
  expect_rows("arranged");
  PairList imported;
  imported.import_state(list.export_state());
  list = imported;
  expect_rows("imported");
  list.build(p, 1.0, 0.02);
  EXPECT_EQ(list.view().i_row, nullptr) << "built";
}

TEST(TouchingInKeyOrder, MergesTheFrontAndTheRestByRank) {
  // Slots 0..9 are the front, 10..19 the rest; rank[q] is slot q's place in key order.
  const std::vector<std::int32_t> rank = {0, 2, 3, 5, 8, 9, 11, 12, 15, 19, 1, 4, 6, 7, 10, 13, 14, 16, 17, 18};
  const std::vector<std::int32_t> touching = {0, 1, 4, 6, 9, 10, 13, 17, 19};  // ascending slots
  std::vector<std::int32_t> out(touching.size(), -1);
  const std::int32_t* merged =
      kernels::touching_in_key_order(touching.data(), touching.size(), 10, rank.data(), out.data());
  ASSERT_EQ(merged, out.data());
  const std::vector<std::int32_t> got(merged, merged + touching.size());
  // By rank: 0 (0), 10 (1), 1 (2), 13 (7), 4 (8), 6 (11), 17 (16), 19 (18), 9 (19).
  EXPECT_EQ(got, (std::vector<std::int32_t>{0, 10, 1, 13, 4, 6, 17, 19, 9}));
  // One run empty: the list is already in key order and comes back as it is.
  EXPECT_EQ(kernels::touching_in_key_order(touching.data(), 5, 10, rank.data(), out.data()), touching.data());
  EXPECT_EQ(kernels::touching_in_key_order(touching.data() + 5, 4, 10, rank.data(), out.data()), touching.data() + 5);
}

TEST(ContactsFirst, StorageOrderChangesNoBitOfARun) {
  const Config c = loose_growth();
  Simulation first(c), keyed(c);
  keyed.set_contacts_first(false);
  const std::int64_t steps_rearranged = run_side_by_side(first, keyed);
  ASSERT_TRUE(keyed.finished());
  // The arrangement must have been in effect for much of the run, or nothing was tested.
  EXPECT_GT(steps_rearranged, first.step_count() / 2);
  ASSERT_GT(first.sample().coordination, 4.0);
  expect_bitwise_same(first.particles(), keyed.particles());
  expect_same_samples(first, keyed);
  const SimulationState a = first.export_state(), b = keyed.export_state();
  EXPECT_EQ(a.pairs.keys, b.pairs.keys);
  EXPECT_EQ(a.pairs.first, b.pairs.first);
  for (std::size_t f = 0; f < kernels::kBlockFields; ++f) {
    EXPECT_EQ(a.history.column(f), b.history.column(f)) << "history field " << f;
    EXPECT_EQ(a.results.column(f), b.results.column(f)) << "result field " << f;
  }
  EXPECT_TRUE(std::equal(a.results.overlap.begin(), a.results.overlap.end(), b.results.overlap.begin(),
                         b.results.overlap.end()));
  EXPECT_TRUE(std::equal(a.results.flags.begin(), a.results.flags.end(), b.results.flags.begin(), b.results.flags.end()));
}

TEST(ContactsFirst, RunContinuedFromAnArrangedStateIsBitwiseTheSame) {
  // The exported state is in key order; the continued run starts from that order and arranges
  // again at its next filter: it must end where the uninterrupted run ends.
  const Config c = loose_growth();
  Simulation whole(c), part(c);
  while (part.volume_fraction() < 0.4 || !rearranged(part.pairs())) {
    ASSERT_LT(part.step_count(), kStepCap) << "no arranged pair list after nu = 0.4";
    part.step();
  }
  Simulation rest = Simulation::from_state(c, part.kernel(), part.export_state());
  while (!whole.finished()) {
    ASSERT_LT(whole.step_count(), kStepCap) << "the run does not finish";
    whole.step();
  }
  while (!rest.finished()) {
    ASSERT_LT(rest.step_count(), kStepCap) << "the continued run does not finish";
    rest.step();
  }
  ASSERT_EQ(whole.step_count(), rest.step_count());
  expect_bitwise_same(whole.particles(), rest.particles());
  expect_same_samples(whole, rest);
}

TEST(ContactsFirst, SplitRunsAreBitwiseTheSameInBothOrders) {
  // Every pair list split in two from the start: each part is arranged on its own.
  const Config c = loose_growth();
  Simulation first(c), keyed(c);
  keyed.set_contacts_first(false);
  first.set_split_pairs(0);
  keyed.set_split_pairs(0);
  const std::int64_t steps_rearranged = run_side_by_side(first, keyed);
  ASSERT_TRUE(keyed.finished());
  EXPECT_GT(steps_rearranged, first.step_count() / 10);
  expect_bitwise_same_by_id(first.particles(), keyed.particles());
  expect_same_samples(first, keyed);
}

TEST(ContactsFirst, NewSplitMidRunArrangesEachPartForIt) {
  // The split point is a place in key order; an arrangement made for another one would mix the
  // two halves in each part's slots. set_split_pairs() filters the list anew then.
  Simulation sim(loose_growth());
  while (sim.volume_fraction() < 0.4 || !rearranged(sim.pairs())) {
    ASSERT_LT(sim.step_count(), kStepCap) << "no arranged pair list after nu = 0.4";
    sim.step();
  }
  const std::int64_t builds = sim.pair_list_builds();
  sim.set_split_pairs(0);
  EXPECT_EQ(sim.pair_list_builds(), builds + 1);
  const std::size_t m = sim.pairs().size(), boundary = std::min(m, 8 * ((m + 15) / 16));
  ASSERT_LT(boundary, m);
  const auto& rank = sim.pairs().key_rank();
  ASSERT_EQ(rank.size(), m) << "still arranged";
  for (std::size_t q = 0; q < m; ++q)
    ASSERT_EQ(q < boundary, static_cast<std::size_t>(rank[q]) < boundary) << "slot " << q;
  for (int s = 0; s < 1000 && !sim.finished(); ++s) sim.step();  // and it steps on
  EXPECT_GT(sim.sample().contacts, 0);
}

// Whether every touching pair is stored in key order (none behind the front out of order).
bool touching_stored_in_key_order(const Simulation& sim) {
  const std::vector<std::int32_t> rows = sim.touching_rows_in_key_order();
  bool in_order = true;
  for (std::size_t k = 1; k < rows.size(); ++k) in_order &= rows[k - 1] < rows[k];
  return in_order;
}

TEST(ContactsFirst, TouchingRowsComeInKeyOrderEachTouchingOnce) {
  Simulation sim(loose_growth());
  // Until some touching pair is stored out of key order (a contact formed since the last filter
  // is stored after the front), or rows taken in storage order would pass the test as well.
  while (sim.volume_fraction() < 0.4 || !rearranged(sim.pairs()) || touching_stored_in_key_order(sim)) {
    ASSERT_LT(sim.step_count(), kStepCap) << "no arranged pair list with a contact behind its front after nu = 0.4";
    sim.step();
  }
  const std::vector<std::int32_t> rows = sim.touching_rows_in_key_order();
  const auto& keys = sim.pairs().keys();
  const auto& flags = sim.pair_results().flags;
  std::size_t touching = 0;
  for (std::uint8_t f : flags) touching += (f & kernels::kTouching) ? 1 : 0;
  ASSERT_GT(touching, 1u);
  ASSERT_EQ(rows.size(), touching);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto q = static_cast<std::size_t>(rows[k]);
    EXPECT_TRUE(flags[q] & kernels::kTouching) << "row " << q;
    if (k > 0) {
      EXPECT_LT(keys[static_cast<std::size_t>(rows[k - 1])], keys[q]) << "at " << k;
    }
  }
}

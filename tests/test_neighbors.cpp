// Cell list, pair list and contact history (engine/src/{cell_list,pair_list,contact_table}.cpp
// and the bookkeeping of Simulation): the pair list finds exactly the pairs a brute-force
// minimum-image search finds; no contact is missed between rebuilds while radii grow; history
// survives rebuilds and re-ordering; a pair across the periodic boundary is the same pair.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "one_pair_loop.hpp"
#include "swell/engine/cell_list.hpp"
#include "swell/engine/config.hpp"
#include "swell/engine/contact_table.hpp"
#include "swell/engine/pair_list.hpp"
#include "swell/engine/particles.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/kernels/reference.hpp"

namespace {

using swell::pair_key;
namespace ref = swell::kernels::reference;
using ref::Vec3;

double wrap(double d, double box_length) { return d - box_length * std::nearbyint(d / box_length); }

double min_image_distance_sq(const swell::Particles& p, std::size_t a, std::size_t b, double L) {
  const double dx = wrap(p.x[a] - p.x[b], L), dy = wrap(p.y[a] - p.y[b], L), dz = wrap(p.z[a] - p.z[b], L);
  return dx * dx + dy * dy + dz * dz;
}

// Every pair within a_i + a_j + extra, minimum image, by id.
std::set<std::uint64_t> brute_force_pairs(const swell::Particles& p, double L, double extra) {
  std::set<std::uint64_t> keys;
  for (std::size_t a = 0; a < p.size(); ++a)
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      const double reach = p.radius[a] + p.radius[b] + extra;
      if (min_image_distance_sq(p, a, b, L) < reach * reach)
        keys.insert(pair_key(std::min(p.id[a], p.id[b]), std::max(p.id[a], p.id[b])));
    }
  return keys;
}

swell::Particles random_particles(std::mt19937_64& rng, std::size_t n, double L, double r_min, double r_max) {
  swell::Particles p;
  p.resize(n);
  std::uniform_real_distribution<double> pos(-0.5 * L, 1.5 * L);  // not wrapped into the box
  std::uniform_real_distribution<double> rad(r_min, r_max);
  std::vector<std::int32_t> ids(n);
  std::iota(ids.begin(), ids.end(), 0);
  std::shuffle(ids.begin(), ids.end(), rng);  // ids not in memory order
  for (std::size_t k = 0; k < n; ++k) {
    p.x[k] = pos(rng);
    p.y[k] = pos(rng);
    p.z[k] = pos(rng);
    p.set_radius(k, rad(rng), 2000.0);
    p.id[k] = ids[k];
  }
  return p;
}

void expect_valid_list(const swell::PairList& list, const swell::Particles& p) {
  const auto& keys = list.keys();
  ASSERT_EQ(list.first().size(), keys.size());
  ASSERT_EQ(list.second().size(), keys.size());
  for (std::size_t q = 0; q < keys.size(); ++q) {
    const auto i = static_cast<std::size_t>(list.first()[q]), j = static_cast<std::size_t>(list.second()[q]);
    ASSERT_LT(p.id[i], p.id[j]) << "pairs are stored with id_i < id_j (model.md section 2)";
    ASSERT_EQ(keys[q], pair_key(p.id[i], p.id[j]));
  }
  const swell::KeyedRows rows = list.rows();  // the storage order may differ (PairList::arrange)
  for (std::size_t k = 1; k < rows.size(); ++k)
    ASSERT_LT(rows.key(k - 1), rows.key(k)) << "sorted by (id_i, id_j), no duplicates";
}

struct ListCase {
  std::size_t n;
  double r_min, r_max, skin;
  int cells_per_side;  // what the cell edge 2 r_max + skin gives in a unit box, at most cbrt(n)
};

class PairListBruteForce : public ::testing::TestWithParam<ListCase> {};

TEST_P(PairListBruteForce, FindsExactlyTheMinimumImagePairsWithinReach) {
  const ListCase c = GetParam();
  const double L = 1.0;
  std::mt19937_64 rng(1000 + c.n);
  for (int trial = 0; trial < 3; ++trial) {
    const swell::Particles p = random_particles(rng, c.n, L, c.r_min, c.r_max);
    swell::PairList list;
    list.build(p, L, c.skin);
    EXPECT_EQ(list.cells().cells_per_side(), c.cells_per_side);
    expect_valid_list(list, p);
    const std::set<std::uint64_t> expected = brute_force_pairs(p, L, c.skin);
    const std::set<std::uint64_t> found(list.keys().begin(), list.keys().end());
    EXPECT_EQ(found.size(), list.keys().size());
    EXPECT_EQ(found, expected) << "cells per side " << list.cells().cells_per_side();
    EXPECT_GT(expected.size(), 0u);
    EXPECT_FALSE(list.needs_rebuild(p));
  }
}

INSTANTIATE_TEST_SUITE_P(
    BoxRadiusSkin, PairListBruteForce,
    ::testing::Values(ListCase{1500, 0.01, 0.04, 0.01, 11},   // 2 r_max + skin = 0.09
                      ListCase{800, 0.03, 0.03, 0.005, 9},    // equal radii, thin skin: 15 by the edge, capped at cbrt(800)
                      ListCase{400, 0.02, 0.06, 0.08, 5},
                      ListCase{200, 0.05, 0.06, 0.1, 4},
                      ListCase{150, 0.08, 0.12, 0.07, 3},     // exactly three cells per side
                      ListCase{100, 0.15, 0.2, 0.05, 2},      // fewer than three: every pair
                      ListCase{60, 0.2, 0.3, 0.1, 1}));       // one cell, reach beyond L/2

TEST(CellList, BinsEveryParticleOnceIntoItsWrappedCell) {
  std::mt19937_64 rng(5);
  const double L = 2.0;
  const swell::Particles p = random_particles(rng, 1000, L, 0.01, 0.02);
  swell::CellList cells;
  cells.build(p.x.data(), p.y.data(), p.z.data(), p.size(), L, 0.3);
  const int m = cells.cells_per_side();
  ASSERT_EQ(m, 6);  // floor(2 / 0.3)
  ASSERT_EQ(cells.cell_count(), 216u);
  const double edge = L / m;
  std::vector<int> seen(p.size(), 0);
  for (std::size_t c = 0; c < cells.cell_count(); ++c) {
    ASSERT_LE(cells.cell_start()[c], cells.cell_start()[c + 1]);
    for (auto u = cells.cell_start()[c]; u < cells.cell_start()[c + 1]; ++u) {
      const auto k = static_cast<std::size_t>(cells.order()[static_cast<std::size_t>(u)]);
      ++seen[k];
      ASSERT_EQ(cells.cell_of()[k], static_cast<std::int32_t>(c));
      auto index = [&](double v) {
        const double w = v - L * std::floor(v / L);
        return std::min(m - 1, static_cast<int>(w / edge));
      };
      ASSERT_EQ(static_cast<int>(c), cells.cell_index(index(p.x[k]), index(p.y[k]), index(p.z[k])));
    }
  }
  for (const int s : seen) ASSERT_EQ(s, 1);
  EXPECT_EQ(cells.cell_index(-1, 0, 0), cells.cell_index(m - 1, 0, 0));
  EXPECT_EQ(cells.cell_index(m, m, -m), cells.cell_index(0, 0, 0));
}

TEST(PairList, NeedsRebuildWhenDisplacementAndGrowthCanCloseTheSkin) {
  std::mt19937_64 rng(9);
  swell::Particles p = random_particles(rng, 100, 1.0, 0.02, 0.03);
  swell::PairList list;
  const double skin = 0.01;
  list.build(p, 1.0, skin);
  EXPECT_FALSE(list.needs_rebuild(p));
  p.x[7] += 0.4 * skin;  // 2 * 0.4 skin < skin
  EXPECT_FALSE(list.needs_rebuild(p));
  p.x[7] += 0.11 * skin;  // 2 * 0.51 skin > skin
  EXPECT_TRUE(list.needs_rebuild(p));
  p.x[7] -= 0.51 * skin;
  p.set_radius(3, p.radius[3] + 0.3 * skin, 2000.0);
  p.x[11] += 0.25 * skin;  // 2 (0.3 + 0.25) skin > skin
  EXPECT_TRUE(list.needs_rebuild(p));
}

TEST(PairList, FilteredListHasExactlyThePairsWithinItsSkinWhileTheWiderSkinCoversIt) {
  std::mt19937_64 rng(11);
  swell::Particles p = random_particles(rng, 1500, 1.0, 0.01, 0.04);
  swell::PairList wide;
  const double wide_skin = 0.02, skin = 0.004;
  wide.build(p, 1.0, wide_skin);
  // Every particle moves by up to 0.2 of the wide skin and grows by 1%: the bounds must leave
  // more than the narrow skin, and the filtered list must be what a brute-force search finds.
  std::uniform_real_distribution<double> step(-0.2 * wide_skin / std::sqrt(3.0), 0.2 * wide_skin / std::sqrt(3.0));
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.x[k] += step(rng), p.y[k] += step(rng), p.z[k] += step(rng);
    p.set_radius(k, 1.01 * p.radius[k], 2000.0);
  }
  wide.note_step(0.2 * wide_skin, 1.01);
  EXPECT_LT(wide.skin_left(), wide_skin - 2 * 0.2 * wide_skin);
  ASSERT_GT(wide.skin_left(), skin);
  swell::PairList narrow;
  narrow.filter(wide, p, 1.0, skin);
  expect_valid_list(narrow, p);
  const std::set<std::uint64_t> expected = brute_force_pairs(p, 1.0, skin);
  const std::set<std::uint64_t> found(narrow.keys().begin(), narrow.keys().end());
  EXPECT_EQ(found, expected);
  EXPECT_GT(expected.size(), 100u);
  EXPECT_LT(expected.size(), wide.size()) << "the narrow skin leaves pairs out";
  EXPECT_EQ(narrow.skin(), skin);
  EXPECT_FALSE(narrow.needs_rebuild(p));
  EXPECT_EQ(narrow.skin_left(), skin);
}

// ---------------------------------------------------------------------------------------------
// A growing system: no touching pair is ever missing from the list.

swell::Config small_config(const std::vector<std::string>& more = {}) {
  // N = 64 at the default spacing (box_length/n_per_side = 0.025/12) and radius, so nu0 is the
  // study's 0.0579; growth sped up a thousand times so that the run reaches nu_max in a few
  // thousand steps while the particles still fly and collide.
  std::vector<std::string> o = {"system.n_per_side=4", "system.box_length=0.008333333333333333", "growth.rate=20",
                                "growth.target_volume_fraction=0.7", "disorder.speed=0.3"};
  o.insert(o.end(), more.begin(), more.end());
  return swell::parse_config("", o);
}

void expect_every_contact_listed(const swell::Simulation& sim, std::int64_t step) {
  const swell::Particles& p = sim.particles();
  const double L = sim.config().system.box_length;
  const auto& keys = sim.pairs().keys();
  for (std::size_t a = 0; a < p.size(); ++a)
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      const double reach = p.radius[a] + p.radius[b];
      if (!(min_image_distance_sq(p, a, b, L) < reach * reach)) continue;
      const std::uint64_t key = pair_key(std::min(p.id[a], p.id[b]), std::max(p.id[a], p.id[b]));
      const std::size_t q = sim.pairs().find(key);
      ASSERT_TRUE(q < keys.size() && keys[q] == key)
          << "step " << step << ": touching pair (" << p.id[a] << ", " << p.id[b] << ") is not in the pair list";
      ASSERT_TRUE(sim.pair_results().flags[q] & swell::kernels::kTouching) << "step " << step;
    }
}

struct GrowthCase {
  double skin;   // neighbor.skin, in units of the largest radius
  double speed;  // disorder.speed: fast particles close the skin by displacement, slow ones by growth
};

class GrowingSystem : public ::testing::TestWithParam<GrowthCase> {};

TEST_P(GrowingSystem, NoContactIsMissedBetweenRebuilds) {
  swell::Simulation sim(small_config({"neighbor.skin=" + std::to_string(GetParam().skin),
                                      "disorder.speed=" + std::to_string(GetParam().speed)}));
  std::int64_t max_contacts = 0;
  while (!sim.finished()) {
    sim.step();
    ASSERT_FALSE(sim.pairs().needs_rebuild(sim.particles()));
    expect_every_contact_listed(sim, sim.step_count());
    if (HasFatalFailure()) return;
    std::int64_t touching = 0;
    for (const auto f : sim.pair_results().flags) touching += (f & swell::kernels::kTouching) ? 1 : 0;
    max_contacts = std::max(max_contacts, touching);
  }
  EXPECT_GT(sim.pair_list_builds(), 5) << "the skin was exercised";
  EXPECT_GE(sim.neighbor_list_builds(), 2) << "the neighbour list was rebuilt during the run";
  EXPECT_GT(sim.pair_list_builds(), sim.neighbor_list_builds()) << "pair lists were filtered from a neighbour list";
  EXPECT_GT(max_contacts, 64) << "dense at the end (Z > 2)";
  EXPECT_DOUBLE_EQ(sim.volume_fraction(), 0.7);
}

INSTANTIATE_TEST_SUITE_P(SkinsAndSpeeds, GrowingSystem,
                         ::testing::Values(GrowthCase{0.05, 0.3}, GrowthCase{0.25, 0.3}, GrowthCase{1.0, 0.3},
                                           GrowthCase{0.25, 1e-3}, GrowthCase{0.05, 0.0}));

// The lists decide only which pairs the kernel looks at: pairs apart have zero results and the
// sums run in pair-key and id order, so the skins (and with them when lists are rebuilt and
// particles re-ordered) change no bit of the trajectory or of the observables.
TEST(GrowingSystem, SkinChangesNoBitOfTheRun) {
  swell::Simulation thin(small_config({"neighbor.skin=0.05"})), thick(small_config({"neighbor.skin=1"}));
  std::int64_t compared = 0;
  while (!thin.finished()) {
    thin.step();
    thick.step();
    if (thin.step_count() % 50 != 0 && !thin.finished()) continue;
    const swell::Sample a = thin.sample(), b = thick.sample();
    ASSERT_EQ(a.kinetic_energy, b.kinetic_energy) << "step " << thin.step_count();
    ASSERT_EQ(a.rotational_energy, b.rotational_energy);
    ASSERT_EQ(a.pressure, b.pressure);
    ASSERT_EQ(a.stress_kinetic, b.stress_kinetic);
    ASSERT_EQ(a.contacts, b.contacts);
    ++compared;
  }
  ASSERT_TRUE(thick.finished());
  EXPECT_GT(thin.neighbor_list_builds(), thick.neighbor_list_builds()) << "the schedules differ";
  EXPECT_GT(compared, 20);
  const swell::Particles& p = thin.particles();
  const swell::Particles& q = thick.particles();
  const std::vector<std::size_t> in_p = p.index_by_id(), in_q = q.index_by_id();
  for (std::size_t k = 0; k < p.size(); ++k) {
    const std::size_t u = in_p[k], v = in_q[k];
    ASSERT_EQ(p.x[u], q.x[v]) << "id " << k;
    ASSERT_EQ(p.vy[u], q.vy[v]);
    ASSERT_EQ(p.wz[u], q.wz[v]);
    ASSERT_EQ(p.radius[u], q.radius[v]);
  }
}

// ---------------------------------------------------------------------------------------------
// History across rebuilds and re-ordering.

// Runs until at least `contacts` pairs touch, with some sliding springs loaded.
void run_until_contacts(swell::Simulation& sim, std::int64_t contacts) {
  for (int q = 0; q < 200000 && !sim.finished(); ++q) {
    sim.step();
    std::int64_t touching = 0;
    for (const auto f : sim.pair_results().flags) touching += (f & swell::kernels::kTouching) ? 1 : 0;
    if (touching >= contacts) return;
  }
  FAIL() << "never reached " << contacts << " contacts";
}

struct HistoryRow {
  double max_overlap;
  Vec3 slide, roll, twist;
};

std::map<std::uint64_t, HistoryRow> history_by_key(const swell::Simulation& sim) {
  namespace K = swell::kernels;
  std::map<std::uint64_t, HistoryRow> out;
  const auto& h = sim.history();
  const auto& keys = sim.pairs().keys();
  for (std::size_t q = 0; q < keys.size(); ++q)
    out[keys[q]] = {h.at(K::kMaxOverlap, q), Vec3(h.at(K::kSlideX, q), h.at(K::kSlideY, q), h.at(K::kSlideZ, q)),
                    Vec3(h.at(K::kRollX, q), h.at(K::kRollY, q), h.at(K::kRollZ, q)),
                    Vec3(h.at(K::kTwistX, q), h.at(K::kTwistY, q), h.at(K::kTwistZ, q))};
  return out;
}

std::size_t nontrivial(const std::map<std::uint64_t, HistoryRow>& rows) {
  std::size_t n = 0;
  for (const auto& [key, row] : rows) n += (row.max_overlap > 0 && row.slide.norm() > 0 && row.roll.norm() > 0) ? 1 : 0;
  return n;
}

class HistoryAcrossRebuild : public ::testing::TestWithParam<swell::KernelKind> {};

TEST_P(HistoryAcrossRebuild, SurvivesPairListRebuild) {
  const swell::KernelKind kernel = GetParam();
  swell::Simulation sim(small_config(), kernel);
  run_until_contacts(sim, 60);
  const auto before = history_by_key(sim);
  ASSERT_GT(nontrivial(before), 20u);
  const std::int64_t builds = sim.pair_list_builds();
  sim.refresh();
  EXPECT_EQ(sim.pair_list_builds(), builds + 1);
  // refresh() rebuilds the list and evaluates the law once with dt = 0 at the current state. The
  // expected history of each pair is therefore the reference law applied to its old row (zero for
  // a new pair) with the same inputs: any row lost or mismatched in the merge shows up here.
  const swell::Particles& p = sim.particles();
  const double L = sim.config().system.box_length;
  const auto& keys = sim.pairs().keys();
  const auto after = history_by_key(sim);
  std::size_t carried = 0;
  for (std::size_t q = 0; q < keys.size(); ++q) {
    const auto i = static_cast<std::size_t>(sim.pairs().first()[q]), j = static_cast<std::size_t>(sim.pairs().second()[q]);
    ref::History h;
    const auto old = before.find(keys[q]);
    if (old != before.end()) {
      h = {old->second.max_overlap, old->second.slide, old->second.roll, old->second.twist};
      ++carried;
    }
    Vec3 branch(p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]);
    for (int c = 0; c < 3; ++c) branch[c] -= L * std::nearbyint(branch[c] / L);
    const ref::Result r = ref::contact(ref::Body{Vec3(p.vx[i], p.vy[i], p.vz[i]), Vec3(p.wx[i], p.wy[i], p.wz[i]), p.radius[i]},
                                       ref::Body{Vec3(p.vx[j], p.vy[j], p.vz[j]), Vec3(p.wx[j], p.wy[j], p.wz[j]), p.radius[j]},
                                       branch, h, sim.config().contact, 0.0);
    const HistoryRow& got = after.at(keys[q]);
    if (kernel == swell::KernelKind::Reference) {  // the same function on the same inputs
      ASSERT_EQ(got.max_overlap, h.max_overlap) << "pair " << q;
      ASSERT_EQ(got.slide, h.sliding_spring) << "pair " << q;
      ASSERT_EQ(got.roll, h.rolling_spring) << "pair " << q;
      ASSERT_EQ(got.twist, h.torsion_spring) << "pair " << q;
      ASSERT_EQ(sim.pair_results().at(swell::kernels::kFx, q), r.force_i.x());
    } else {  // the batch kernel agrees with the reference to round-off (design.md)
      const double tol = 1e-12;
      ASSERT_NEAR(got.max_overlap, h.max_overlap, tol * h.max_overlap) << "pair " << q;
      ASSERT_NEAR((got.slide - h.sliding_spring).norm(), 0.0, tol * h.sliding_spring.norm()) << "pair " << q;
      ASSERT_NEAR((got.roll - h.rolling_spring).norm(), 0.0, tol * h.rolling_spring.norm()) << "pair " << q;
      ASSERT_NEAR((got.twist - h.torsion_spring).norm(), 0.0, tol * h.torsion_spring.norm()) << "pair " << q;
      ASSERT_NEAR(sim.pair_results().at(swell::kernels::kFx, q), r.force_i.x(), tol * r.force_i.norm()) << "pair " << q;
    }
    ASSERT_EQ(sim.pair_results().flags[q], r.flags);
  }
  EXPECT_GT(carried, 0u);
  // Every touching pair of the old list is in the new one (the positions did not change).
  for (const auto& [key, row] : before) {
    if (row.max_overlap > 0) {
      EXPECT_TRUE(after.count(key)) << key;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, HistoryAcrossRebuild,
                         ::testing::Values(swell::KernelKind::Reference, swell::KernelKind::Simd),
                         [](const ::testing::TestParamInfo<swell::KernelKind>& param_info) {
                           return std::string(param_info.param == swell::KernelKind::Reference ? "Reference" : "Simd");
                         });

TEST(ContactHistory, MergeCarriesRowsOfCommonKeysOnly) {
  swell::ContactTable old;
  old.resize(4);
  const std::vector<std::uint64_t> old_keys = {pair_key(0, 1), pair_key(0, 5), pair_key(2, 3), pair_key(7, 9)};
  for (std::size_t q = 0; q < 4; ++q) {
    old.at(swell::kernels::kMaxOverlap, q) = 1.0 + static_cast<double>(q);
    old.at(swell::kernels::kSlideY, q) = 10.0 + static_cast<double>(q);
    old.at(swell::kernels::kRollZ, q) = 20.0 + static_cast<double>(q);
    old.at(swell::kernels::kTwistX, q) = 30.0 + static_cast<double>(q);
  }
  const std::vector<std::uint64_t> new_keys = {pair_key(0, 2), pair_key(0, 5), pair_key(1, 2), pair_key(7, 9),
                                               pair_key(8, 9)};
  swell::ContactTable merged;
  const std::vector<std::int32_t> in_key_order;
  merged.merge_from(old, {old_keys, in_key_order}, {new_keys, in_key_order});
  ASSERT_EQ(merged.size(), 5u);
  const double expected_max[5] = {0.0, 2.0, 0.0, 4.0, 0.0};
  for (std::size_t q = 0; q < 5; ++q) {
    EXPECT_EQ(merged.at(swell::kernels::kMaxOverlap, q), expected_max[q]) << q;
    EXPECT_EQ(merged.at(swell::kernels::kSlideY, q), expected_max[q] == 0.0 ? 0.0 : expected_max[q] + 9.0) << q;
    EXPECT_EQ(merged.at(swell::kernels::kRollZ, q), expected_max[q] == 0.0 ? 0.0 : expected_max[q] + 19.0) << q;
    EXPECT_EQ(merged.at(swell::kernels::kTwistX, q), expected_max[q] == 0.0 ? 0.0 : expected_max[q] + 29.0) << q;
    EXPECT_EQ(merged.at(swell::kernels::kSlideX, q), 0.0);
  }
}

TEST(ContactHistory, BlockedRowsKeepTheirFieldsApartAndZeroTheRowsTheyGain) {
  // The fields are blocked (kernels/arrays.hpp): each row's field reads and writes alone, and
  // a table shrunk and grown again gets zero rows, also where they share the old last block.
  swell::ContactTable t;
  t.resize(13);
  for (std::size_t f = 0; f < swell::kernels::kBlockFields; ++f) {
    std::vector<double> values(13);
    for (std::size_t q = 0; q < 13; ++q) values[q] = 100.0 * static_cast<double>(f) + static_cast<double>(q);
    t.set_column(f, values);
  }
  for (std::size_t f = 0; f < swell::kernels::kBlockFields; ++f)
    for (std::size_t q = 0; q < 13; ++q) ASSERT_EQ(t.at(f, q), 100.0 * static_cast<double>(f) + static_cast<double>(q));
  t.resize(10);
  t.resize(16);
  for (std::size_t f = 0; f < swell::kernels::kBlockFields; ++f) {
    const std::vector<double> column = t.column(f);
    ASSERT_EQ(column.size(), 16u);
    for (std::size_t q = 0; q < 16; ++q)
      EXPECT_EQ(column[q], q < 10 ? 100.0 * static_cast<double>(f) + static_cast<double>(q) : 0.0) << f << " " << q;
  }
  EXPECT_THROW(t.set_column(0, std::vector<double>(15)), std::invalid_argument);
}

TEST(ContactHistory, MergeFindsRowsStoredOutOfKeyOrder) {
  // Old rows stored as keys 2, 0, 3, 1 of the sorted list; new rows as 4, 1, 3, 0, 2 (by_key:
  // the rows in key order). Row contents follow their keys wherever they are stored.
  const std::vector<std::uint64_t> sorted_old = {pair_key(0, 1), pair_key(0, 5), pair_key(2, 3), pair_key(7, 9)};
  const std::vector<std::int32_t> old_store = {2, 0, 3, 1}, old_by_key = {1, 3, 0, 2};
  swell::ContactTable old;
  old.resize(4);
  std::vector<std::uint64_t> old_keys(4);
  for (std::size_t r = 0; r < 4; ++r) {
    old_keys[r] = sorted_old[static_cast<std::size_t>(old_store[r])];
    old.at(swell::kernels::kSlideY, r) = 10.0 + static_cast<double>(old_store[r]);  // 10 + the key's sorted index
  }
  const std::vector<std::uint64_t> sorted_new = {pair_key(0, 2), pair_key(0, 5), pair_key(1, 2), pair_key(7, 9),
                                                 pair_key(8, 9)};
  const std::vector<std::int32_t> new_store = {4, 1, 3, 0, 2}, new_by_key = {3, 1, 4, 2, 0};
  std::vector<std::uint64_t> new_keys(5);
  for (std::size_t r = 0; r < 5; ++r) new_keys[r] = sorted_new[static_cast<std::size_t>(new_store[r])];
  swell::ContactTable merged;
  merged.merge_from(old, {old_keys, old_by_key}, {new_keys, new_by_key});
  // Common keys: (0, 5), old sorted index 1, stored in new row 1; (7, 9), old index 3, new row 2.
  const double expected[5] = {0.0, 11.0, 13.0, 0.0, 0.0};
  for (std::size_t r = 0; r < 5; ++r) EXPECT_EQ(merged.at(swell::kernels::kSlideY, r), expected[r]) << "row " << r;
}

std::vector<std::int32_t> random_permutation(std::size_t n, std::uint64_t seed) {
  std::vector<std::int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

// index of each id
std::vector<std::size_t> index_of_id(const swell::Particles& p) {
  std::vector<std::size_t> out(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) out[static_cast<std::size_t>(p.id[k])] = k;
  return out;
}

TEST(ContactHistory, SurvivesReorderingAndTrajectoriesFollowTheIds) {
  swell::Simulation plain(small_config()), shuffled(small_config());
  run_until_contacts(plain, 40);
  while (shuffled.step_count() < plain.step_count()) shuffled.step();
  const auto before = history_by_key(shuffled);
  ASSERT_GT(nontrivial(before), 10u);
  shuffled.reorder(random_permutation(shuffled.particles().size(), 77));
  // Same id at a new place in memory.
  std::size_t n_moved = 0;
  for (std::size_t k = 0; k < shuffled.particles().size(); ++k) n_moved += shuffled.particles().id[k] != plain.particles().id[k];
  EXPECT_GT(n_moved, 50u);
  // Every pair of the new list that was in the old one keeps its history bit for bit; the touching
  // pairs all are.
  const auto after = history_by_key(shuffled);
  for (const auto& [key, row] : before) {
    const auto it = after.find(key);
    if (row.max_overlap > 0) {
      ASSERT_TRUE(it != after.end()) << "touching pair lost on reorder";
    }
    if (it == after.end()) continue;
    EXPECT_EQ(it->second.max_overlap, row.max_overlap);
    EXPECT_EQ(it->second.slide, row.slide);
    EXPECT_EQ(it->second.roll, row.roll);
    EXPECT_EQ(it->second.twist, row.twist);
  }
  expect_valid_list(shuffled.pairs(), shuffled.particles());
  // Then the same physics, per id.
  for (int q = 0; q < 1500 && !plain.finished(); ++q) {
    plain.step();
    shuffled.step();
  }
  const auto& a = plain.particles();
  const auto& b = shuffled.particles();
  const auto ia = index_of_id(a), ib = index_of_id(b);
  const double L = plain.config().system.box_length;
  double v_scale = 0, w_scale = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    v_scale = std::max(v_scale, std::hypot(a.vx[k], a.vy[k], a.vz[k]));
    w_scale = std::max(w_scale, std::hypot(a.wx[k], a.wy[k], a.wz[k]));
  }
  for (std::size_t id = 0; id < a.size(); ++id) {
    const std::size_t u = ia[id], v = ib[id];
    // Different summation order may change the last bits; a chaotic many-body run amplifies
    // them, but over 1500 steps not beyond 1e-12 of the scales (checked against L, max |v|, |w|).
    EXPECT_NEAR(a.x[u], b.x[v], 1e-12 * L) << id;
    EXPECT_NEAR(a.y[u], b.y[v], 1e-12 * L) << id;
    EXPECT_NEAR(a.z[u], b.z[v], 1e-12 * L) << id;
    EXPECT_NEAR(a.vx[u], b.vx[v], 1e-12 * v_scale) << id;
    EXPECT_NEAR(a.vy[u], b.vy[v], 1e-12 * v_scale) << id;
    EXPECT_NEAR(a.vz[u], b.vz[v], 1e-12 * v_scale) << id;
    EXPECT_NEAR(a.wx[u], b.wx[v], 1e-12 * w_scale) << id;
    EXPECT_NEAR(a.wy[u], b.wy[v], 1e-12 * w_scale) << id;
    EXPECT_NEAR(a.wz[u], b.wz[v], 1e-12 * w_scale) << id;
    EXPECT_EQ(a.radius[u], b.radius[v]);
  }
}

TEST(ContactHistory, ReorderingIsBitwiseNeutral) {
  // design.md: per-pair results are added to the particles in a fixed order, that of the pairs
  // sorted by (id_i, id_j), so the memory order of the particles cannot change any particle's
  // sum: the trajectories per id are identical to the bit.
  swell::Simulation plain(small_config()), shuffled(small_config());
  run_until_contacts(plain, 40);
  while (shuffled.step_count() < plain.step_count()) shuffled.step();
  shuffled.reorder(random_permutation(shuffled.particles().size(), 78));
  for (int q = 0; q < 500 && !plain.finished(); ++q) {
    plain.step();
    shuffled.step();
  }
  const auto& a = plain.particles();
  const auto& b = shuffled.particles();
  const auto ia = index_of_id(a), ib = index_of_id(b);
  for (std::size_t id = 0; id < a.size(); ++id) {
    const std::size_t u = ia[id], v = ib[id];
    ASSERT_EQ(a.x[u], b.x[v]) << id;
    ASSERT_EQ(a.vy[u], b.vy[v]) << id;
    ASSERT_EQ(a.wz[u], b.wz[v]) << id;
    ASSERT_EQ(a.fx[u], b.fx[v]) << id;
  }
}

// ---------------------------------------------------------------------------------------------
// Periodic boundary.

struct LoopResult {
  Vec3 force, torque_i, torque_j;
  double max_overlap;
  Vec3 slide;
  std::uint8_t flags;
};

LoopResult loop_one(const Vec3& ri, const Vec3& rj, const ref::Body& bi, const ref::Body& bj, const ref::History& h,
                    double L, const swell::kernels::ContactParams& params) {
  const auto r = swell::testing::contact_loop_one_pair(ri, rj, bi, bj, h, L, params, 1e-6);
  return {r.force_i, r.torque_i, r.torque_j, r.history.max_overlap, r.history.sliding_spring, r.flags};
}

TEST(PeriodicBoundary, PairAcrossTheBoundaryActsLikeThePairInside) {
  const swell::Config config = swell::parse_config("", {});
  const auto& params = config.contact;
  const double L = 0.025, a = 5e-4;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 n = Vec3(g(rng), g(rng), g(rng)).normalized();
    const Vec3 branch = n * (2 * a - 2e-5);
    const ref::Body bi{Vec3(g(rng), g(rng), g(rng)) * 0.05, Vec3(g(rng), g(rng), g(rng)) * 50.0, a};
    const ref::Body bj{Vec3(g(rng), g(rng), g(rng)) * 0.05, Vec3(g(rng), g(rng), g(rng)) * 50.0, a};
    ref::History h;
    h.max_overlap = 2.5e-5;
    h.sliding_spring = (Vec3(g(rng), g(rng), g(rng)) * 1e-6);
    h.sliding_spring -= n * n.dot(h.sliding_spring);
    h.rolling_spring = n.cross(h.sliding_spring);
    h.torsion_spring = n * 3e-7;
    const Vec3 centre(0.5 * L, 0.5 * L, 0.5 * L);
    const LoopResult inside = loop_one(centre + branch, centre, bi, bj, h, L, params);
    // j just inside a corner, i across the faces: wrapped into the box, and unwrapped by whole
    // boxes in either direction (positions are not wrapped in the engine).
    const Vec3 corner(1e-4, L - 2e-4, 3e-4);
    Vec3 wrapped = corner + branch;
    for (int c = 0; c < 3; ++c) wrapped[c] -= L * std::floor(wrapped[c] / L);
    for (const Vec3& shift : {Vec3(0, 0, 0), Vec3(3 * L, -2 * L, L), Vec3(-L, 0, -5 * L)}) {
      const LoopResult across = loop_one(wrapped + shift, corner, bi, bj, h, L, params);
      // The branch vector is rebuilt from coordinates of size up to 5 L: its round-off is
      // ~ 8 eps 5 L = 2e-16 absolute against an overlap of 2e-5, 1e-11 relative, which the
      // normal force inherits (k delta); allow 1e-9 relative of the force.
      const double f = inside.force.norm(), t = inside.torque_i.norm();
      ASSERT_EQ(across.flags, inside.flags);
      ASSERT_NEAR((across.force - inside.force).norm(), 0.0, 1e-9 * f) << trial;
      ASSERT_NEAR((across.torque_i - inside.torque_i).norm(), 0.0, 1e-9 * t) << trial;
      ASSERT_NEAR((across.torque_j - inside.torque_j).norm(), 0.0, 1e-9 * t) << trial;
      ASSERT_NEAR(across.max_overlap, inside.max_overlap, 1e-9 * inside.max_overlap);
      ASSERT_NEAR((across.slide - inside.slide).norm(), 0.0, 1e-9 * inside.slide.norm());
    }
  }
}

TEST(PeriodicBoundary, SimulationListsAndComputesAPairAcrossTheBoundary) {
  // Move particle 0 (lattice site (0,0,0)) towards -x until it overlaps particle n-1 (site
  // (n-1,0,0)) through the x faces; its position leaves the box. The pair must be listed and its
  // force must be the one of the same pair set up inside the box.
  swell::Simulation sim(swell::parse_config("", {"system.n_per_side=3", "system.box_length=0.00625", "disorder.speed=0"}));
  swell::Particles& p = sim.mutable_particles();
  const double s = sim.lattice_spacing(), a = p.radius[0], delta = 1e-5;
  ASSERT_EQ(p.id[0], 0);
  ASSERT_EQ(p.id[2], 2);
  p.x[0] -= s - 2 * a + delta;
  ASSERT_LT(p.x[0], 0.0);
  sim.refresh();
  const auto& keys = sim.pairs().keys();
  const std::size_t q = sim.pairs().find(pair_key(0, 2));
  ASSERT_TRUE(q < keys.size() && keys[q] == pair_key(0, 2));
  EXPECT_TRUE(sim.pair_results().flags[q] & swell::kernels::kTouching);
  EXPECT_NEAR(sim.pair_results().overlap[q], delta, 1e-9 * delta);
  // Inside: i = particle 0 at +x of j (branch from j to i is +x across the face).
  ref::History h;
  const ref::Result r = ref::contact(ref::Body{Vec3::Zero(), Vec3::Zero(), a}, ref::Body{Vec3::Zero(), Vec3::Zero(), a},
                                     Vec3(2 * a - delta, 0, 0), h, sim.config().contact, 0.0);
  EXPECT_NEAR(sim.pair_results().at(swell::kernels::kFx, q), r.force_i.x(), 1e-9 * r.force_i.norm());
  EXPECT_GT(sim.pair_results().at(swell::kernels::kFx, q), 0.0) << "particle 0 is pushed towards +x, away from its neighbour across -x";
  // The engine's pass: +F on particle 0, -F on particle 2.
  EXPECT_NEAR(p.fx[0] + p.fx[2], 0.0, 1e-12 * r.force_i.norm());
}

// First pair of a batch of 8 (in pair-list order) that is apart and marked kApartZeroed, after
// stepping `sim` until there is one; the SIMD loop skips such batches but for their overlaps.
std::size_t step_until_marked_batch(swell::Simulation& sim) {
  for (int step = 0; step < 20000 && !sim.finished(); ++step) {
    sim.step();
    const auto& flags = sim.pair_results().flags;
    for (std::size_t q = 0; q + 8 <= flags.size(); q += 8)
      if (std::all_of(flags.begin() + static_cast<long>(q), flags.begin() + static_cast<long>(q + 8),
                      [](std::uint8_t f) { return f == swell::kernels::kApartZeroed; }))
        return q;
  }
  ADD_FAILURE() << "no batch of 8 pairs apart";
  return 0;
}

// After one step, the history of the pair with `key` (which must still be apart) is zero.
void expect_reset_after_a_step(swell::Simulation& sim, std::uint64_t key) {
  sim.step();
  const auto& keys = sim.pairs().keys();
  const std::size_t q = sim.pairs().find(key);
  ASSERT_TRUE(q < keys.size() && keys[q] == key);
  ASSERT_LT(sim.pair_results().overlap[q], 0.0);
  EXPECT_EQ(sim.history().at(swell::kernels::kSlideX, q), 0.0) << "N8: the history of a pair apart is reset";
  EXPECT_EQ(sim.history().at(swell::kernels::kMaxOverlap, q), 0.0);
}

TEST(ApartZeroed, HistoryWrittenThroughMutableHistoryIsResetWhileThePairIsApart) {
  swell::Simulation sim(small_config({"neighbor.skin=1", "growth.rate=2"}), swell::KernelKind::Simd);
  const std::size_t q = step_until_marked_batch(sim);
  const std::uint64_t key = sim.pairs().keys()[q + 3];
  sim.mutable_history().at(swell::kernels::kSlideX, q + 3) = 1e-7;
  sim.mutable_history().at(swell::kernels::kMaxOverlap, q + 3) = 1e-6;
  expect_reset_after_a_step(sim, key);
}

TEST(ApartZeroed, HistoryEditedInAnExportedStateIsResetWhileThePairIsApart) {
  swell::Simulation sim(small_config({"neighbor.skin=1", "growth.rate=2"}), swell::KernelKind::Simd);
  const std::size_t q = step_until_marked_batch(sim);
  swell::SimulationState state = sim.export_state();
  const std::uint64_t key = state.pairs.keys[q + 5];
  state.history.at(swell::kernels::kSlideX, q + 5) = 1e-7;
  state.history.at(swell::kernels::kMaxOverlap, q + 5) = 1e-6;
  swell::Simulation restored = swell::Simulation::from_state(sim.config(), swell::KernelKind::Simd, std::move(state));
  expect_reset_after_a_step(restored, key);
}

}  // namespace

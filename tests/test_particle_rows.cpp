// The particles kept in the kernel's rows (Simulation::set_particle_rows) change no bit: a growth
// run with the rows and the same run in the arrays end in the same state, step for step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "particle_rows.hpp"
#include "particles_compare.hpp"
#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/kernels/params.hpp"
#include "swell/kernels/touching_list.hpp"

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

// The engine keeps particles in rows only in builds with AVX2 (Simulation::rows_apply).
#if defined(__AVX2__)
#define SWELL_SKIP_WITHOUT_ROWS()
#else
#define SWELL_SKIP_WITHOUT_ROWS() GTEST_SKIP() << "this build has no AVX2: the engine never keeps the particles in rows"
#endif

TEST(ParticleRows, GrowthRunIsBitwiseTheSameInRowsAndInArrays) {
  SWELL_SKIP_WITHOUT_ROWS();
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
  for (std::size_t f = 0; f < swell::kernels::kBlockFields; ++f)
    EXPECT_EQ(a.history.column(f), b.history.column(f)) << "history field " << f;
}

TEST(ParticleRows, SingleStepsGiveTheStepsOfAdvance) {
  // step() brings the arrays up to date after every step; advance() only at its end.
  SWELL_SKIP_WITHOUT_ROWS();
  const Config c = growth();
  Simulation stepped(c), advanced(c);
  for (int k = 0; k < 20000; ++k) stepped.step();
  advanced.advance(20000);
  ASSERT_GT(stepped.row_steps(), 0);
  EXPECT_EQ(stepped.row_steps(), advanced.row_steps());
  expect_bitwise_same(stepped.particles(), advanced.particles());
  expect_same_masses(stepped.particles(), advanced.particles());
}

#if defined(__AVX512F__)
// Rows of random particles and forces, 64-byte aligned as the engine's.
struct RandomRows {
  std::vector<double> storage;
  double *particles, *forces;
  RandomRows(std::size_t n, std::uint32_t seed) : storage(20 * n + 16) {
    particles = storage.data() + (8 - reinterpret_cast<std::uintptr_t>(storage.data()) / 8 % 8) % 8;
    forces = particles + (12 * n + 7) / 8 * 8;
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> value(-1.0, 1.0), positive(0.5, 2.0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t f = 0; f < 10; ++f) particles[12 * i + f] = value(random);
      particles[12 * i + 3] = 1e-3 * positive(random);
      particles[12 * i + 10] = positive(random), particles[12 * i + 11] = positive(random);
      for (std::size_t f = 0; f < 6; ++f) forces[8 * i + f] = value(random);
      forces[8 * i + 6] = forces[8 * i + 7] = 0.0;
    }
  }
};

template <bool Grow, bool Owed>
void expect_forms_agree(std::size_t begin, std::size_t end) {
  namespace rows = swell::particle_rows;
  constexpr std::size_t n = 37;
  RandomRows a(n, 7), b(n, 7);
  const double owed = 0.3, half = 0.5, dt = 0.7, factor = 1.0 + 3e-7, gb = 0.2, gbr = 0.4;
  const rows::FirstHalf fa = rows::rows_first_half_avx2<Grow, Owed>(a.particles, a.forces, begin, end, owed, half, dt, factor, gb, gbr);
  const rows::FirstHalf fb = rows::rows_first_half_avx512<Grow, Owed>(b.particles, b.forces, begin, end, owed, half, dt, factor, gb, gbr);
  for (std::size_t k = 0; k < 20 * n + 8; ++k)
    ASSERT_EQ(std::memcmp(&a.particles[k], &b.particles[k], sizeof(double)), 0)
        << "Grow " << Grow << " Owed " << Owed << ", particles [" << begin << ", " << end << "): double " << k
        << " of the rows (" << a.particles[k] << " and " << b.particles[k] << ")";
  for (int c = 0; c < 3; ++c) EXPECT_EQ(fa.largest_sq[c], fb.largest_sq[c]) << "component " << c;
  // Each is the largest square of that component of the new velocities, so their sum bounds
  // every |v|^2 (the pair list's test needs no more), and by at most 3 times the largest.
  double largest[3] = {0.0, 0.0, 0.0}, exact = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    const double* v = b.particles + 12 * i + 4;
    for (int c = 0; c < 3; ++c) largest[c] = std::max(largest[c], v[c] * v[c]);
    exact = std::max(exact, v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  for (int c = 0; c < 3; ++c) EXPECT_EQ(fb.largest_sq[c], largest[c]) << "component " << c;
  EXPECT_GE(fb.speed_sq_bound(), exact);
  EXPECT_LE(fb.speed_sq_bound(), 3.0 * exact * (1.0 + 1e-15));
  // Only the checks' finiteness is read: they add in different orders.
  EXPECT_TRUE(std::isfinite(fb.owed_check) && std::isfinite(fb.position_check));
}

// The AVX-512 first half (one particle a 512-bit vector), which the engine takes in such builds,
// writes every bit of the rows as the AVX2 form does, also on ranges of odd length and with an
// odd start, and finds the same largest squares of the velocity components.
TEST(ParticleRows, FirstHalfFormsGiveTheSameBits) {
  for (const auto& [begin, end] : {std::pair<std::size_t, std::size_t>{0, 37}, {0, 36}, {3, 20}, {5, 6}, {8, 8}}) {
    expect_forms_agree<true, true>(begin, end);
    expect_forms_agree<true, false>(begin, end);
    expect_forms_agree<false, true>(begin, end);
    expect_forms_agree<false, false>(begin, end);
  }
}

// A non-finite velocity after the owed kick shows in the check, which the step turns into an error.
TEST(ParticleRows, FirstHalfCheckSeesANonFiniteVelocity) {
  RandomRows rows(9, 3);
  rows.forces[8 * 4 + 1] = std::numeric_limits<double>::infinity();
  const auto f = swell::particle_rows::rows_first_half_avx512<true, true>(rows.particles, rows.forces, 0, 9, 0.3, 0.5, 0.7,
                                                                          1.0, 0.2, 0.4);
  EXPECT_FALSE(std::isfinite(f.owed_check));
}
#endif

// The ordered sums on rows exist in builds with AVX2 (rows_ordered_sum's 256-bit form without AVX-512).
#if defined(__AVX2__)
// The ordered sum over the pairs as stored (rows_ordered_sum_stored, which the engine takes where
// nearly every pair of the front touches) and the list form both add the terms of the touching
// pairs into the rows in the order of the arrays' two passes (the order of the engine's one pass,
// add_particle_sums), bit for bit: pairs in key order
// with runs of one and more pairs, apart pairs first, last and between, whose results (NaN here)
// must be skipped, all pairs apart, windows that start and end inside a block of eight, and
// pairs stored as a front and a rest behind it (each in key order, as PairList::arrange leaves
// them), merged by their places in key order.
TEST(ParticleRows, OrderedSumAsStoredGivesTheBitsOfTheList) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> value(-1.0, 1.0), uniform(0.0, 1.0);
  const std::size_t n = 40;
  int cases = 0;
  for (const double behind_share : {0.0, 0.1, 0.3})
    for (const double apart_share : {0.0, 0.02, 0.1, 0.5, 1.0})
      for (const std::size_t trim : {std::size_t{0}, std::size_t{3}}) {
        if (behind_share > 0.0 && trim > 0) continue;  // a window is part of a front in the engine
        // Pairs in key order: their particles, terms (nine columns) and flags.
        std::vector<std::int32_t> key_i, key_j;
        for (std::int32_t i = 0; i < static_cast<std::int32_t>(n); ++i)
          for (std::int32_t j = i + 1; j < static_cast<std::int32_t>(n); ++j)
            if (random() % 7 == 0) key_i.push_back(i), key_j.push_back(j);
        const std::size_t m = key_i.size();
        std::vector<std::vector<double>> key_terms(9, std::vector<double>(m));
        std::vector<std::uint8_t> key_flags(m);
        std::vector<bool> behind(m);
        for (std::size_t k = 0; k < m; ++k) {
          const bool apart = k == 0 || k + 1 == m || uniform(random) < apart_share;
          // Other flag bits beside kTouching, as the kernel sets them, must not matter.
          key_flags[k] = apart ? swell::kernels::kApartZeroed
                               : (swell::kernels::kTouching | (k % 3 == 0 ? swell::kernels::kSliding : 0));
          for (auto& t : key_terms) t[k] = apart ? std::numeric_limits<double>::quiet_NaN() : value(random);
          behind[k] = uniform(random) < behind_share;
        }
        // Stored: the front, then the rest, each in key order; rank[slot] is the slot's key place.
        std::vector<std::int32_t> pi, pj, rank;
        std::vector<std::vector<double>> t(9);
        std::vector<std::uint8_t> flags;
        for (const bool back : {false, true})
          for (std::size_t k = 0; k < m; ++k) {
            if (behind[k] != back) continue;
            pi.push_back(key_i[k]), pj.push_back(key_j[k]), flags.push_back(key_flags[k]);
            rank.push_back(static_cast<std::int32_t>(k));
            for (int d = 0; d < 9; ++d) t[d].push_back(key_terms[d][k]);
          }
        const auto front = static_cast<std::size_t>(std::count(behind.begin(), behind.end(), false));
        const std::size_t begin = trim, front_end = front - trim, end = behind_share > 0.0 ? m : front_end;
        std::vector<std::int32_t> list;  // the touching slots, ascending
        for (std::size_t q = begin; q < end; ++q)
          if (flags[q] & swell::kernels::kTouching) list.push_back(static_cast<std::int32_t>(q));
        const std::size_t in_front =
            static_cast<std::size_t>(std::lower_bound(list.begin(), list.end(), front_end) - list.begin());
        std::vector<std::int32_t> merged_storage(list.size() + 1);
        const std::int32_t* merged = swell::kernels::touching_in_key_order(
            list.data(), list.size(), static_cast<std::int32_t>(front_end), rank.data(), merged_storage.data());
        auto fresh_rows = [&] {
          std::vector<double> rows(8 * n + 8);
          for (std::size_t k = 0; k < 8 * n; ++k) rows[k] = (k % 8 < 6) ? value(random) : 0.0;
          return rows;
        };
        // 64-byte aligned rows with the same starting values for both forms.
        alignas(64) static double a[8 * 64], b[8 * 64];
        const std::vector<double> start = fresh_rows();
        std::memcpy(a, start.data(), 8 * n * sizeof(double)), std::memcpy(b, start.data(), 8 * n * sizeof(double));
        // The nine terms blocked, as the engine keeps its pair results (kernels/arrays.hpp).
        swell::aligned_vector<double> blocks(swell::kernels::blocked_size(m), 0.0);
        for (std::size_t q = 0; q < m; ++q)
          for (std::size_t d = 0; d < 9; ++d) blocks[swell::kernels::blocked_index(q, d)] = t[d][q];
        swell::particle_rows::rows_ordered_sum(pi.data(), pj.data(), blocks.data(), merged, list.size(), a);
        swell::particle_rows::rows_ordered_sum_stored(pi.data(), pj.data(), blocks.data(), flags.data(),
                                                      swell::kernels::kTouching, begin, front_end,
                                                      list.data() + in_front, list.size() - in_front, rank.data(), b);
        // The two passes (the second particles' terms in pair order, then every run's sum),
        // written out plainly over the touching pairs in key order.
        std::vector<std::int32_t> by_key;
        for (std::size_t k = 0; k < m; ++k) {
          const auto q = static_cast<std::size_t>(std::find(rank.begin(), rank.end(), k) - rank.begin());
          if (q >= begin && q < end && (flags[q] & swell::kernels::kTouching)) by_key.push_back(static_cast<std::int32_t>(q));
        }
        ASSERT_EQ(by_key.size(), list.size());
        std::vector<double> plain = start;
        for (const std::int32_t q : by_key) {
          double* row = plain.data() + 8 * static_cast<std::size_t>(pj[q]);
          for (int d = 0; d < 3; ++d) row[d] += -t[d][q];
          for (int d = 3; d < 6; ++d) row[d] += t[d + 3][q];
        }
        for (std::size_t u = 0; u < by_key.size();) {
          const std::int32_t i = pi[by_key[u]];
          double run[6] = {0, 0, 0, 0, 0, 0};
          for (; u < by_key.size() && pi[by_key[u]] == i; ++u)
            for (int d = 0; d < 6; ++d) run[d] += t[d][by_key[u]];
          for (int d = 0; d < 6; ++d) plain[8 * static_cast<std::size_t>(i) + d] += run[d];
        }
        const auto where = [&] {
          return testing::Message() << "behind share " << behind_share << ", apart share " << apart_share
                                    << ", front [" << begin << ", " << front_end << ") of " << end << " pairs";
        };
        for (std::size_t k = 0; k < 8 * n; ++k) {
          ASSERT_EQ(std::memcmp(&a[k], &plain[k], sizeof(double)), 0)
              << "list form, " << where() << ", particle " << k / 8 << " term " << k % 8 << ": " << a[k] << " and "
              << plain[k];
          ASSERT_EQ(std::memcmp(&b[k], &plain[k], sizeof(double)), 0)
              << "stored form, " << where() << ", particle " << k / 8 << " term " << k % 8 << ": " << b[k] << " and "
              << plain[k];
        }
        if (apart_share == 1.0) {
          EXPECT_EQ(std::memcmp(b, start.data(), 8 * n * sizeof(double)), 0);
        }
        if (apart_share <= 0.1) {
          EXPECT_GT(list.size(), m / 2) << where();
        }
        if (behind_share > 0.0 && apart_share < 1.0) {
          EXPECT_LT(in_front, list.size()) << where();  // some touching pairs lie behind the front
        }
        ++cases;
      }
  EXPECT_EQ(cases, 20);
}
#endif

}  // namespace

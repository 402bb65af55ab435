#pragma once
// The particle update of a step on particles kept in the kernel's packed rows (Simulation's
// rows, set_particle_rows): the first half step, the ordered sum of the contacts' forces, the
// inverses' resync and the second half kick, each the same arithmetic as its twin on the arrays
// in simulation.cpp, so that both give the same bits. Internal to the engine;
// bench/first_half_rows.cpp times the first half.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "swell/engine/particles.hpp"
#include "swell/kernels/arrays.hpp"

namespace swell::particle_rows {

// The mass a growth step gives a particle of the new radius r. The arrays' first half and the
// rows' (through export_rows) both take it from here, so that the two give the same bits.
inline double grown_mass(double density, double r) {
  constexpr double kSphere = 4.0 / 3.0 * 3.14159265358979323846;
  return density * kSphere * r * r * r;
}

struct FirstHalf {
  // For the pair-list test: the largest vx^2, vy^2 and vz^2 over the particles. Their sum
  // (speed_sq_bound) bounds every |v|^2 from above, by at most 3 times the largest. The exact
  // largest |v|^2 cost the rows' first half a sixth of its time in shuffles and adds. With the
  // looser bound the pair lists are filtered more often (a third more in a default run): the
  // steps below nu = 0.6 were 1.02-1.03 times as fast, the dense ones 1-5% slower, the whole
  // run 1.03-1.06 times as fast (docs/benchmarks.md, "Twenty-eighth session"). Kept apart until
  // the end, so that the bound does not depend on how the particles were split into chunks and
  // threads.
  double largest_sq[3] = {0.0, 0.0, 0.0};
  double owed_check = 0.0;    // finite iff every full-step velocity of the owed kick is
  double position_check = 0.0;  // finite iff every new position is
  double speed_sq_bound() const { return largest_sq[0] + largest_sq[1] + largest_sq[2]; }
  // The first half of both sets of particles: `o` taken in after this one (the checks' sums
  // in that order). A default FirstHalf is that of no particle.
  void add(const FirstHalf& o) {
    for (int c = 0; c < 3; ++c) largest_sq[c] = std::max(largest_sq[c], o.largest_sq[c]);
    owed_check += o.owed_check;
    position_check += o.position_check;
  }
};
#if defined(__AVX2__)
// kick_drift_grow on the particles in rows ([x y z a][vx vy vz wx][wy wz im ii], the forces in
// [fx fy fz tx][ty tz 0 0]), operation for operation: the same bits without the copy into the
// kernel's rows that the arrays need every step (docs/benchmarks.md, "Nineteenth session").
// Two particles at a time: their [wy wz] and [im ii] halves and their [ty tz] torques are paired
// into full 256-bit vectors, so that no multiplication runs on the rows' idle lanes (15 a
// particle on one row per vector, 10 here: "Twentieth session"). Lane by lane: x + v dt in lanes
// 0-2 of the new [x y z a], the new radius a * factor in lane 3; the inverse mass and inertia,
// broadcast from their lanes, scale the forces and torques; lanes 6 and 7 of a force row are
// never written and stay zero. The masses are not kept: export_rows() computes them from the
// radii as this loop's arrays twin does. The checks' sums add in another order (an odd last
// particle, paired with a copy of itself, twice), which only their finiteness is read for.
// rows_first_half below takes the AVX-512 form where the build has it.
template <bool Grow, bool Owed>
FirstHalf rows_first_half_avx2(double* __restrict P, double* __restrict FR, std::size_t begin, std::size_t end,
                               double owed, double half, double dt, double factor, double gamma_b, double gamma_br) {
  const double f2 = factor * factor;
  const double inv3 = 1.0 / (f2 * factor), inv5 = inv3 / f2;
  const __m256d owed_v = _mm256_set1_pd(owed), half_v = _mm256_set1_pd(half), factor_v = _mm256_set1_pd(factor);
  const __m256d drift = _mm256_setr_pd(dt, dt, dt, 0.0);
  const __m256d inverses = _mm256_setr_pd(inv3, inv5, inv3, inv5);
  const __m256d minus_gb = _mm256_set1_pd(-gamma_b), minus_gbr = _mm256_set1_pd(-gamma_br), zero = _mm256_setzero_pd();
  __m256d largest = zero, check = zero;
  __m256d positions = zero;
  auto two = [&](double* p1, double* q1, double* p2, double* q2) __attribute__((always_inline)) {
    __m256d a1 = _mm256_load_pd(p1), b1 = _mm256_load_pd(p1 + 4);
    __m256d a2 = _mm256_load_pd(p2), b2 = _mm256_load_pd(p2 + 4);
    const __m256d c1 = _mm256_load_pd(p1 + 8), c2 = _mm256_load_pd(p2 + 8);
    const __m256d ii1 = _mm256_broadcast_sd(p1 + 11), ii2 = _mm256_broadcast_sd(p2 + 11);
    const __m256d tb1 = _mm256_mul_pd(_mm256_load_pd(q1), _mm256_blend_pd(_mm256_broadcast_sd(p1 + 10), ii1, 0x8));
    const __m256d tb2 = _mm256_mul_pd(_mm256_load_pd(q2), _mm256_blend_pd(_mm256_broadcast_sd(p2 + 10), ii2, 0x8));
    __m256d w = _mm256_permute2f128_pd(c1, c2, 0x20);    // [wy1 wz1 wy2 wz2]
    __m256d inv = _mm256_permute2f128_pd(c1, c2, 0x31);  // [im1 ii1 im2 ii2]
    const __m256d t = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(q1 + 4)), _mm_load_pd(q2 + 4), 1);
    const __m256d tc = _mm256_mul_pd(t, _mm256_blend_pd(ii1, ii2, 0xC));
    if constexpr (Owed) {
      b1 = _mm256_add_pd(b1, _mm256_mul_pd(tb1, owed_v));
      b2 = _mm256_add_pd(b2, _mm256_mul_pd(tb2, owed_v));
      w = _mm256_add_pd(w, _mm256_mul_pd(tc, owed_v));
      check = _mm256_add_pd(check, _mm256_add_pd(_mm256_add_pd(b1, b2), w));
    }
    b1 = _mm256_add_pd(b1, _mm256_mul_pd(tb1, half_v));
    b2 = _mm256_add_pd(b2, _mm256_mul_pd(tb2, half_v));
    w = _mm256_add_pd(w, _mm256_mul_pd(tc, half_v));
    const __m256d old_r = _mm256_blend_pd(_mm256_broadcast_sd(p1 + 3), _mm256_broadcast_sd(p2 + 3), 0xC);
    const __m256d r = Grow ? _mm256_mul_pd(old_r, factor_v) : old_r;  // [r1 r1 r2 r2]
    a1 = _mm256_blend_pd(_mm256_add_pd(a1, _mm256_mul_pd(b1, drift)), _mm256_permute2f128_pd(r, r, 0x00), 0x8);
    a2 = _mm256_blend_pd(_mm256_add_pd(a2, _mm256_mul_pd(b2, drift)), r, 0x8);
    if constexpr (Grow) inv = _mm256_mul_pd(inv, inverses);
    positions = _mm256_add_pd(positions, _mm256_add_pd(a1, a2));
    const __m256d q = _mm256_mul_pd(_mm256_mul_pd(minus_gbr, r), r);  // [q1 q1 q2 q2], B2's -g_br a a
    _mm256_store_pd(p1, a1), _mm256_store_pd(p1 + 4, b1);
    _mm256_store_pd(p2, a2), _mm256_store_pd(p2 + 4, b2);
    _mm256_store_pd(p1 + 8, _mm256_permute2f128_pd(w, inv, 0x20));
    _mm256_store_pd(p2 + 8, _mm256_permute2f128_pd(w, inv, 0x31));
    _mm256_store_pd(q1, _mm256_mul_pd(b1, _mm256_blend_pd(minus_gb, _mm256_permute2f128_pd(q, q, 0x00), 0x8)));
    _mm256_store_pd(q2, _mm256_mul_pd(b2, _mm256_blend_pd(minus_gb, q, 0x8)));
    const __m256d d = _mm256_mul_pd(w, q);
    _mm_store_pd(q1 + 4, _mm256_castpd256_pd128(d));
    _mm_store_pd(q2 + 4, _mm256_extractf128_pd(d, 1));
    // The largest squares of vx, vy and vz (lane 3, wx wx, is not read).
    largest = _mm256_max_pd(_mm256_max_pd(_mm256_mul_pd(b1, b1), _mm256_mul_pd(b2, b2)), largest);
  };
  std::size_t i = begin;
  for (; i + 2 <= end; i += 2) two(P + 12 * i, FR + 8 * i, P + 12 * (i + 1), FR + 8 * (i + 1));
  if (i < end) {
    alignas(32) double copy_p[12], copy_q[8];
    std::memcpy(copy_p, P + 12 * i, sizeof copy_p), std::memcpy(copy_q, FR + 8 * i, sizeof copy_q);
    two(P + 12 * i, FR + 8 * i, copy_p, copy_q);
  }
  alignas(32) double l[4], c4[4], x4[4];
  _mm256_store_pd(l, largest), _mm256_store_pd(c4, check), _mm256_store_pd(x4, positions);
  return {{l[0], l[1], l[2]}, c4[0] + c4[1] + c4[2] + c4[3], x4[0] + x4[1] + x4[2]};
}

#if defined(__AVX512F__)
// Lane moves as vector shuffles: GCC 12's intrinsics for them pass an undefined vector that
// -Wmaybe-uninitialized reports.
inline __m256d low_half(__m512d x) { return __builtin_shufflevector(x, x, 0, 1, 2, 3); }
inline __m512d joined(__m256d a, __m256d b) { return __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7); }
inline __m512d unpack_low(__m512d a, __m512d b) { return __builtin_shufflevector(a, b, 0, 8, 2, 10, 4, 12, 6, 14); }
inline __m512d unpack_high(__m512d a, __m512d b) { return __builtin_shufflevector(a, b, 1, 9, 3, 11, 5, 13, 7, 15); }
// The even or odd 128-bit quarters of a, then those of b.
inline __m512d even_quarters(__m512d a, __m512d b) {
  return __builtin_shufflevector(a, b, 0, 1, 4, 5, 8, 9, 12, 13);
}
inline __m512d odd_quarters(__m512d a, __m512d b) {
  return __builtin_shufflevector(a, b, 2, 3, 6, 7, 10, 11, 14, 15);
}

// rows_first_half_avx2 with one particle a 512-bit vector: [vx vy vz wx wy wz im ii] is one
// unaligned load (rows are 12 doubles), and the force row [fx fy fz tx ty tz 0 0] another, so
// that the kick, the owed kick and the new inverses are one multiplication or addition each.
// Lanes 6 and 7 of the forces are zero, so the kick's product there is zero and leaves im and ii
// as they are; the new forces are written with those lanes masked to zero. Every lane does what it does in
// rows_first_half_avx2, so the rows get the same bits (ParticleRows tests); the squared speeds'
// components of two particles are in one vector, their largest added as the arrays add them. On a core
// with full-width 512-bit units (Zen 5) this is 1.31-1.33 times as fast as the two-particle
// 256-bit form (bench/first_half_rows, docs/benchmarks.md "Twenty-first session"). The force
// rows must be 64-byte aligned, as the engine's are.
template <bool Grow, bool Owed>
FirstHalf rows_first_half_avx512(double* __restrict P, double* __restrict FR, std::size_t begin, std::size_t end,
                                 double owed, double half, double dt, double factor, double gamma_b, double gamma_br) {
  const double f2 = factor * factor;
  const double inv3 = 1.0 / (f2 * factor), inv5 = inv3 / f2;
  const __m512d owed_v = _mm512_set1_pd(owed), half_v = _mm512_set1_pd(half), factor_v = _mm512_set1_pd(factor);
  const __m256d drift = _mm256_setr_pd(dt, dt, dt, 0.0);
  const __m512d inverses = _mm512_setr_pd(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, inv3, inv5);
  const __m512d minus_gb = _mm512_set1_pd(-gamma_b), minus_gbr = _mm512_set1_pd(-gamma_br);
  // Two sets of running sums, one for each particle of a pair, so that their chains of
  // dependent adds are half as long.
  __m512d check[2] = {_mm512_setzero_pd(), _mm512_setzero_pd()};
  __m256d positions[2] = {_mm256_setzero_pd(), _mm256_setzero_pd()};
  __m512d largest = _mm512_setzero_pd();
  // One particle's first half; returns its new [vx vy vz wx].
  auto one = [&](std::size_t i, int set) __attribute__((always_inline)) {
    double* p = P + 12 * i;
    double* q = FR + 8 * i;
    __m512d vw = _mm512_loadu_pd(p + 4);
    const __m512d scale = _mm512_mask_blend_pd(0x38, _mm512_set1_pd(p[10]), _mm512_set1_pd(p[11]));
    const __m512d kick = _mm512_mul_pd(_mm512_load_pd(q), scale);
    if constexpr (Owed) {
      vw = _mm512_add_pd(vw, _mm512_mul_pd(kick, owed_v));
      check[set] = _mm512_mask_add_pd(check[set], 0x3F, check[set], vw);
    }
    vw = _mm512_add_pd(vw, _mm512_mul_pd(kick, half_v));
    // The radius broadcast from memory and kept a vector: left to itself, GCC multiplies the
    // radius and the damping as scalars and broadcasts the results, two shuffles a particle on a
    // pipe the multiplications need (the loop 1.08 times as fast without them).
    __m512d old_r = _mm512_set1_pd(p[3]);
    __asm__("" : "+v"(old_r));
    const __m512d r = Grow ? _mm512_mul_pd(old_r, factor_v) : old_r;
    const __m256d v = low_half(vw);
    // x + v dt in lanes 0-2, the new radius in lane 3.
    const __m256d x = _mm256_mask_add_pd(low_half(r), 0x7, _mm256_load_pd(p), _mm256_mul_pd(v, drift));
    if constexpr (Grow) vw = _mm512_mask_mul_pd(vw, 0xC0, vw, inverses);
    positions[set] = _mm256_add_pd(positions[set], x);
    const __m512d damping = _mm512_mul_pd(_mm512_mul_pd(minus_gbr, r), r);  // B2's -g_br a a
    _mm256_store_pd(p, x);
    _mm512_storeu_pd(p + 4, vw);
    _mm512_store_pd(q, _mm512_maskz_mul_pd(0x3F, vw, _mm512_mask_blend_pd(0x38, minus_gb, damping)));
    return v;
  };
  // The largest squares of vx, vy and vz so far, in lanes 0-2 and 4-6.
  auto speeds = [&](__m256d v1, __m256d v2) __attribute__((always_inline)) {
    const __m512d v = joined(v1, v2);
    // (The masked form: GCC 12 warns of the unmasked one's undefined source.)
    largest = _mm512_mask_max_pd(largest, 0x77, _mm512_mul_pd(v, v), largest);
  };
  std::size_t i = begin;
  for (; i + 2 <= end; i += 2) {
    const __m256d v1 = one(i, 0), v2 = one(i + 1, 1);
    speeds(v1, v2);
  }
  if (i < end) {
    const __m256d v1 = one(i, 0);
    speeds(v1, v1);
  }
  alignas(64) double l[8], c8[8], x4[4];
  _mm512_store_pd(l, largest), _mm512_store_pd(c8, _mm512_add_pd(check[0], check[1]));
  _mm256_store_pd(x4, _mm256_add_pd(positions[0], positions[1]));
  double c = 0.0;
  for (double v : c8) c += v;
  return {{std::max(l[0], l[4]), std::max(l[1], l[5]), std::max(l[2], l[6])}, c, x4[0] + x4[1] + x4[2]};
}
#endif

// The first half step on rows, in the widest form the build has.
template <bool Grow, bool Owed>
FirstHalf rows_first_half(double* __restrict P, double* __restrict FR, std::size_t begin, std::size_t end, double owed,
                          double half, double dt, double factor, double gamma_b, double gamma_br) {
#if defined(__AVX512F__)
  return rows_first_half_avx512<Grow, Owed>(P, FR, begin, end, owed, half, dt, factor, gamma_b, gamma_br);
#else
  return rows_first_half_avx2<Grow, Owed>(P, FR, begin, end, owed, half, dt, factor, gamma_b, gamma_br);
#endif
}

// A particle's six terms of a force row, [fx fy fz tx ty tz]: one 512-bit vector with zeros in
// lanes 6 and 7 where the build has AVX-512, so that a row takes them with one load, one
// addition and one store (steps about 1% faster than with two of each: docs/benchmarks.md,
// "Twenty-fourth session"); else a 256-bit and a 128-bit vector. Lanes 0-5 get the same
// additions either way: the same bits. Rows must be 64-byte aligned (32 without AVX-512).
struct RowTerms {
#if defined(__AVX512F__)
  __m512d v = _mm512_setzero_pd();
  RowTerms() = default;
  RowTerms(__m256d low, __m128d high) : v(joined(low, _mm256_zextpd128_pd256(high))) {}
  void operator+=(const RowTerms& o) { v = _mm512_add_pd(v, o.v); }
  void add_to(double* row) const { _mm512_store_pd(row, _mm512_add_pd(_mm512_load_pd(row), v)); }
#else
  __m256d low = _mm256_setzero_pd();
  __m128d high = _mm_setzero_pd();
  RowTerms() = default;
  RowTerms(__m256d l, __m128d h) : low(l), high(h) {}
  void operator+=(const RowTerms& o) { low = _mm256_add_pd(low, o.low), high = _mm_add_pd(high, o.high); }
  void add_to(double* row) const {
    _mm256_store_pd(row, _mm256_add_pd(_mm256_load_pd(row), low));
    _mm_store_pd(row + 4, _mm_add_pd(_mm_load_pd(row + 4), high));
  }
#endif
};

// Pair k's terms of the ordered sum: those of its first particle [f ti] and of its second
// [-f tj] (a row r gets r + (-f) for r - f, the same bits), from the blocked result fields
// (kernels/arrays.hpp).
struct PairTermColumns {
  const double* __restrict blocks;
  // Pair k's slot: its field f at field_offset(f) from it (eight consecutive pairs there from a
  // multiple of 8).
  [[gnu::always_inline]] const double* slot(std::size_t k) const { return blocks + kernels::blocked_slot(k); }
};
struct PairTermRows {
  RowTerms first, second;
};
[[gnu::always_inline]] inline PairTermRows pair_terms(const PairTermColumns& c, std::size_t k) {
  auto pair = [](const double* a, const double* b) { return _mm_loadh_pd(_mm_load_sd(a), b); };
  using namespace kernels;
  const double* const b = c.slot(k);
  auto f = [b](ResultField n) { return b + field_offset(n); };
  const __m256d negate_force = _mm256_castsi256_pd(_mm256_setr_epi64x(INT64_MIN, INT64_MIN, INT64_MIN, 0));
  const __m256d force = _mm256_insertf128_pd(_mm256_castpd128_pd256(pair(f(kFx), f(kFy))), pair(f(kFz), f(kTix)), 1);
  const __m256d to_j = _mm256_blend_pd(_mm256_xor_pd(force, negate_force), _mm256_broadcast_sd(f(kTjx)), 0x8);
  return {RowTerms(force, pair(f(kTiy), f(kTiz))), RowTerms(to_j, pair(f(kTjy), f(kTjz)))};
}

// The ordered sum over pairs in key order, pair by pair or eight at a time (for
// rows_ordered_sum_stored below): the run of a first particle i is added to i's row where the
// next pair of another first particle starts (before that pair's terms, which go to other rows:
// a pair's second particle follows its first in key order, so it is never the particle of the
// run before), and each pair's terms of its second particle j, minus the force and its torque
// tj, go into j's row at once. Pairs are keyed (id_i, id_j) with id_i < id_j, so all of i's
// second-particle terms come before its run: the additions are those of the arrays' sum
// (add_particle_sums), in its order, with each pair's results read once. (The list form,
// rows_ordered_sum, was 1.3-3% slower a step at nu = 0.2 and in the loose state written with
// this class, and 1-4% slower with blocks of eight: docs/benchmarks.md, "Twenty-seventh
// session".)
class OrderedSum {
 public:
  OrderedSum(const std::int32_t* __restrict pi, const std::int32_t* __restrict pj, const PairTermColumns& columns,
             double* __restrict rows)
      : pi_(pi), pj_(pj), columns_(columns), rows_(rows) {}
  // Pair k, in contact.
  [[gnu::always_inline]] void pair(std::size_t k) {
    start(k);
    const PairTermRows terms = pair_terms(columns_, k);
    terms.second.add_to(rows_ + 8 * static_cast<std::size_t>(pj_[k]));
    run_ += terms.first;
  }
#if defined(__AVX512F__)
  // Pairs k..k+7 (k a multiple of 8: one block), all in contact. Their nine fields are loaded as
  // vectors and transposed into one row per pair, [fx fy fz tix tiy tiz tjx tjy], with 24
  // shuffles, in place of nine scalar loads and their inserts a pair. A row is i's terms in lanes 0-5 (added under a mask, so that
  // the run's lanes 6 and 7 stay zero); one permute with the tjz column and a sign flip make j's,
  // [-fx -fy -fz tjx tjy tjz 0 0]. Lane for lane these are pair_terms' rows: the same bits.
  [[gnu::always_inline]] void eight(std::size_t k) {
    using namespace kernels;
    const double* const b = columns_.slot(k);
    auto at = [b](ResultField f) __attribute__((always_inline)) { return _mm512_load_pd(b + field_offset(f)); };
    const __m512d t0 = unpack_low(at(kFx), at(kFy)), t1 = unpack_high(at(kFx), at(kFy));
    const __m512d t2 = unpack_low(at(kFz), at(kTix)), t3 = unpack_high(at(kFz), at(kTix));
    const __m512d t4 = unpack_low(at(kTiy), at(kTiz)), t5 = unpack_high(at(kTiy), at(kTiz));
    const __m512d t6 = unpack_low(at(kTjx), at(kTjy)), t7 = unpack_high(at(kTjx), at(kTjy));
    const __m512d last = at(kTjz);
    const __m512d u0 = even_quarters(t0, t2), u1 = odd_quarters(t0, t2);
    const __m512d u2 = even_quarters(t1, t3), u3 = odd_quarters(t1, t3);
    const __m512d u4 = even_quarters(t4, t6), u5 = odd_quarters(t4, t6);
    const __m512d u6 = even_quarters(t5, t7), u7 = odd_quarters(t5, t7);
    const __m512d row[8] = {even_quarters(u0, u4), even_quarters(u2, u6), even_quarters(u1, u5), even_quarters(u3, u7),
                            odd_quarters(u0, u4),  odd_quarters(u2, u6),  odd_quarters(u1, u5),  odd_quarters(u3, u7)};
    const __m512i negate_force = _mm512_setr_epi64(INT64_MIN, INT64_MIN, INT64_MIN, 0, 0, 0, 0, 0);
    auto lane = [&](std::size_t l) __attribute__((always_inline)) {
      start(k + l);
      run_.v = _mm512_mask_add_pd(run_.v, 0x3F, run_.v, row[l]);
      const __m512i pick = _mm512_setr_epi64(0, 1, 2, 6, 7, 8 + static_cast<long long>(l), 0, 0);
      const __m512d to_j = _mm512_castsi512_pd(
          _mm512_xor_si512(_mm512_castpd_si512(_mm512_maskz_permutex2var_pd(0x3F, row[l], pick, last)), negate_force));
      double* j = rows_ + 8 * static_cast<std::size_t>(pj_[k + l]);
      _mm512_store_pd(j, _mm512_add_pd(_mm512_load_pd(j), to_j));
    };
    lane(0), lane(1), lane(2), lane(3), lane(4), lane(5), lane(6), lane(7);
  }
#endif
  // The last run into its row.
  void finish() {
    if (i_ >= 0) run_.add_to(rows_ + 8 * static_cast<std::size_t>(i_));
    i_ = -1;
  }

 private:
  [[gnu::always_inline]] void start(std::size_t k) {
    if (pi_[k] != i_) {
      if (i_ >= 0) run_.add_to(rows_ + 8 * static_cast<std::size_t>(i_));
      run_ = RowTerms();
      i_ = pi_[k];
    }
  }
  const std::int32_t* __restrict pi_;
  const std::int32_t* __restrict pj_;
  PairTermColumns columns_;
  double* __restrict rows_;
  RowTerms run_;        // the run of particle i_ so far
  std::int32_t i_ = -1;  // none yet
};

// The ordered sum (Simulation::contact_part) into the force rows, in one pass over the touching
// pairs in key order: each pair's terms of its second particle j (minus the force, its torque
// tj) into j's row at once, and of its first particle (the force, ti) into a running sum that
// goes into i's row where i's run of pairs ends. Pairs are keyed (id_i, id_j) with id_i < id_j,
// so all of i's second-particle terms come before its run: the additions are those of the
// arrays' sum (add_particle_sums), in its order, with each pair's result fields read once. A
// form without the branch at a run's end (the row chosen by masks, a scratch row elsewhere) was slower in the engine's steps
// (docs/benchmarks.md, "Twenty-first session"). The touching pairs mostly come in runs of
// consecutive rows (in the dense state 25 breaks in 5858 pairs), so the next pair is taken to be
// the next row and checked against the list by a branch: the loads of a pair's results then wait
// for no load of the list (the sum alone 1.06-1.13 times as fast, the steps 1.00-1.025:
// docs/benchmarks.md, "Twenty-sixth session"). The empty asm keeps GCC from replacing the
// guess by the list's value, which both branches hold.
inline void rows_ordered_sum(const std::int32_t* __restrict pi, const std::int32_t* __restrict pj,
                             const double* __restrict results, const std::int32_t* __restrict list, std::size_t count,
                             double* __restrict rows) {
  if (count == 0) return;
  const PairTermColumns columns{results};
  RowTerms run;  // i's run so far
  std::size_t q = static_cast<std::size_t>(list[0]);
  std::int32_t i = pi[q];
  // Pair k's terms; `next` is the first particle of the pair after it (-1 after the last).
  auto add = [&](std::size_t k, std::int32_t next) __attribute__((always_inline)) {
    const PairTermRows terms = pair_terms(columns, k);
    terms.second.add_to(rows + 8 * static_cast<std::size_t>(pj[k]));
    run += terms.first;
    if (next != i) {  // i's run ends here
      run.add_to(rows + 8 * static_cast<std::size_t>(i));
      run = RowTerms();
    }
    i = next;
  };
  for (const std::int32_t *l = list, *last = list + count - 1; l != last; ++l) {
    std::size_t following = q + 1;
    if (__builtin_expect(static_cast<std::size_t>(l[1]) != following, 0))
      following = static_cast<std::size_t>(l[1]);
    else
      __asm__("" : "+r"(following));
    add(q, pi[following]);
    q = following;
  }
  add(q, -1);
}

// rows_ordered_sum over the pairs [begin, end) as stored, which must be in key order, those
// apart skipped by their flag (`touching`: the flag bit of a pair in contact), and the
// `behind_count` touching pairs `behind` (ascending slots past `end`, also in key order) merged
// in by their places in key order, `rank` (PairList::key_rank; unread without pairs behind): the
// same additions in the same order, without the merged list. Where nearly every pair touches
// the branch that skips the others is predicted, and each pair's loads wait for no load of a
// list (the steps 1.00-1.04 times as fast as with the guessing form, docs/benchmarks.md,
// "Twenty-sixth session"). Eight pairs that all touch, with no pair from behind among them, go
// as one block. Returns how many of the pairs in [begin, end) touch.
inline std::size_t rows_ordered_sum_stored(const std::int32_t* __restrict pi, const std::int32_t* __restrict pj,
                                           const double* __restrict results, const std::uint8_t* __restrict flags,
                                           std::uint8_t touching, std::size_t begin, std::size_t end,
                                           const std::int32_t* __restrict behind, std::size_t behind_count,
                                           const std::int32_t* __restrict rank, double* __restrict rows) {
  OrderedSum sum(pi, pj, {results}, rows);
  // The next pair from behind and its place in key order (past every place once none is left).
  std::size_t b = 0;
  std::int32_t next_rank = behind_count ? rank[behind[0]] : std::numeric_limits<std::int32_t>::max();
  auto behind_before = [&](std::int32_t place) __attribute__((always_inline)) {
    while (__builtin_expect(next_rank < place, 0)) {
      sum.pair(static_cast<std::size_t>(behind[b]));
      next_rank = ++b < behind_count ? rank[behind[b]] : std::numeric_limits<std::int32_t>::max();
    }
  };
  std::size_t in_contact = 0;
  auto one = [&](std::size_t k) __attribute__((always_inline)) {
    if (behind_count) behind_before(rank[k]);
    if (__builtin_expect((flags[k] & touching) != 0, 1)) sum.pair(k), ++in_contact;
  };
  std::size_t k = begin;
#if defined(__AVX512F__)
  for (; k < end && k % 8 != 0; ++k) one(k);  // eight at a time from a block's start
  const std::uint64_t all_touch = 0x0101010101010101ULL * touching;
  for (; k + 8 <= end; k += 8) {
    std::uint64_t eight_flags;
    std::memcpy(&eight_flags, flags + k, 8);
    if (__builtin_expect((eight_flags & all_touch) == all_touch && (!behind_count || next_rank > rank[k + 7]), 1)) {
      sum.eight(k);
      in_contact += 8;
    } else {
      for (std::size_t l = 0; l < 8; ++l) one(k + l);
    }
  }
#endif
  for (; k < end; ++k) one(k);
  for (; b < behind_count; ++b) sum.pair(static_cast<std::size_t>(behind[b]));
  sum.finish();
  return in_contact;
}

// The second-particle terms alone (minus the force, the torque tj: pair_terms' `second`, which
// the ordered sum adds at the same place) of the pairs `slots` (in key order) that touch, each
// into its second particle's row. The owner split of two threads (Simulation::contact_sum)
// adds with it the terms that the first part's pairs owe the second part's rows, before the
// second part's own sum: each such row then gets its additions in key order, as from the sum
// over all pairs.
inline void rows_add_second_terms(const std::int32_t* __restrict pj, const double* __restrict results,
                                  const std::uint8_t* __restrict flags, std::uint8_t touching,
                                  const std::int32_t* __restrict slots, std::size_t count, double* __restrict rows) {
  const PairTermColumns columns{results};
  for (std::size_t u = 0; u < count; ++u) {
    const auto q = static_cast<std::size_t>(slots[u]);
    if (flags[q] & touching) pair_terms(columns, q).second.add_to(rows + 8 * static_cast<std::size_t>(pj[q]));
  }
}

// Particles::resync_inverses on the rows, right after a growth step's first half: the masses
// are those that step gives (grown_mass), as the arrays' resync reads them.
inline void rows_resync_inverses(double* __restrict P, std::size_t begin, std::size_t end, double density) {
  for (std::size_t k = begin; k < end; ++k) {
    double* row = P + 12 * k;
    const double m = grown_mass(density, row[3]);
    row[10] = 1.0 / m;
    row[11] = Particles::inverse_inertia(m, row[3]);
  }
}

// finish_particles<false, true> on the rows.
inline double rows_kick(double* __restrict P, const double* __restrict FR, std::size_t begin, std::size_t end, double half) {
  const __m256d half_v = _mm256_set1_pd(half);
  __m256d check = _mm256_setzero_pd();
  for (std::size_t i = begin; i < end; ++i) {
    double* pr = P + 12 * i;
    const double* fr = FR + 8 * i;
    __m256d b = _mm256_load_pd(pr + 4), c = _mm256_load_pd(pr + 8);
    const __m256d im = _mm256_broadcast_sd(pr + 10), ii = _mm256_broadcast_sd(pr + 11);
    b = _mm256_add_pd(b, _mm256_mul_pd(_mm256_mul_pd(_mm256_load_pd(fr), _mm256_blend_pd(im, ii, 0x8)), half_v));
    c = _mm256_add_pd(c, _mm256_mul_pd(_mm256_mul_pd(_mm256_load_pd(fr + 4), ii), half_v));
    _mm256_store_pd(pr + 4, b);
    _mm256_store_pd(pr + 8, c);
    check = _mm256_add_pd(check, _mm256_add_pd(b, c));
  }
  alignas(32) double c4[4];
  _mm256_store_pd(c4, check);
  return c4[0] + c4[1] + c4[2] + c4[3];
}
#endif

}  // namespace swell::particle_rows

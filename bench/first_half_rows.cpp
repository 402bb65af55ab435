// The engine's first half step on particles in rows (particle_rows::rows_first_half, two
// particles a vector) against the nineteenth session's form of it, one particle's row a
// 256-bit vector, copied below as it was: the same operations lane by lane, so both must give
// the same bits, which the program checks. N = 1728 (or the argument) particles in chunks of 256
// as a step takes them, the growth step with the owed kick (a run's common case), 101 rounds of
// 200 steps alternating, medians. docs/benchmarks.md, "Twentieth session".
// Run: taskset -c 0 build/bench/first_half_rows [N]
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "particle_rows.hpp"

#if defined(__AVX2__)
namespace {

using swell::particle_rows::FirstHalf;

// The nineteenth session's loop (bcffa7f), unchanged but for its name.
template <bool Grow, bool Owed>
FirstHalf one_per_vector(double* __restrict P, double* __restrict FR, std::size_t begin, std::size_t end, double owed,
                          double half, double dt, double factor, double gamma_b, double gamma_br) {
  const double f2 = factor * factor;
  const double inv3 = 1.0 / (f2 * factor), inv5 = inv3 / f2;
  const __m256d owed_v = _mm256_set1_pd(owed), half_v = _mm256_set1_pd(half), factor_v = _mm256_set1_pd(factor);
  const __m256d keep_grow = _mm256_setr_pd(1.0, 1.0, 1.0, Grow ? factor : 1.0);
  const __m256d drift = _mm256_setr_pd(dt, dt, dt, 0.0);
  const __m256d inverses = _mm256_setr_pd(1.0, 1.0, inv3, inv5);
  const __m256d minus_gb = _mm256_set1_pd(-gamma_b), minus_gbr = _mm256_set1_pd(-gamma_br), zero = _mm256_setzero_pd();
  // Four sets of accumulators, so that their chains of dependent adds do not bound the loop.
  struct Sums {
    __m256d largest, smallest, check, positions;
  };
  Sums acc[4];
  for (Sums& u : acc) u = {zero, _mm256_set1_pd(std::numeric_limits<double>::infinity()), zero, zero};
  auto one = [&](std::size_t i, Sums& u) __attribute__((always_inline)) {
    double* pr = P + 12 * i;
    double* fr = FR + 8 * i;
    __m256d a = _mm256_load_pd(pr), b = _mm256_load_pd(pr + 4), c = _mm256_load_pd(pr + 8);
    const __m256d im = _mm256_broadcast_sd(pr + 10), ii = _mm256_broadcast_sd(pr + 11);
    const __m256d tb = _mm256_mul_pd(_mm256_load_pd(fr), _mm256_blend_pd(im, ii, 0x8));
    const __m256d tc = _mm256_mul_pd(_mm256_load_pd(fr + 4), ii);
    if constexpr (Owed) {
      b = _mm256_add_pd(b, _mm256_mul_pd(tb, owed_v));
      c = _mm256_add_pd(c, _mm256_mul_pd(tc, owed_v));
      u.check = _mm256_add_pd(u.check, _mm256_add_pd(b, c));
    }
    b = _mm256_add_pd(b, _mm256_mul_pd(tb, half_v));
    c = _mm256_add_pd(c, _mm256_mul_pd(tc, half_v));
    a = _mm256_add_pd(_mm256_mul_pd(a, keep_grow), _mm256_mul_pd(b, drift));
    if constexpr (Grow) c = _mm256_mul_pd(c, inverses);
    u.positions = _mm256_add_pd(u.positions, a);
    // The new radius, a * factor as in lane 3 of a, from its own broadcast.
    const __m256d r = Grow ? _mm256_mul_pd(_mm256_broadcast_sd(pr + 3), factor_v) : _mm256_broadcast_sd(pr + 3);
    const __m256d q = _mm256_mul_pd(_mm256_mul_pd(minus_gbr, r), r);
    _mm256_store_pd(pr, a);
    _mm256_store_pd(pr + 4, b);
    _mm256_store_pd(pr + 8, c);
    _mm256_store_pd(fr, _mm256_mul_pd(b, _mm256_blend_pd(minus_gb, q, 0x8)));
    _mm256_store_pd(fr + 4, _mm256_mul_pd(c, _mm256_blend_pd(q, zero, 0xC)));
    // vx vx + vy vy + vz vz in lane 0, added in the arrays' order.
    const __m256d sq = _mm256_mul_pd(b, b);
    const __m128d low = _mm256_castpd256_pd128(sq);
    const __m128d speed = _mm_add_pd(_mm_add_pd(low, _mm_unpackhi_pd(low, low)), _mm256_extractf128_pd(sq, 1));
    u.largest = _mm256_max_pd(_mm256_castpd128_pd256(speed), u.largest);
    u.smallest = _mm256_min_pd(r, u.smallest);
  };
  std::size_t i = begin;
  for (; i + 4 <= end; i += 4) one(i, acc[0]), one(i + 1, acc[1]), one(i + 2, acc[2]), one(i + 3, acc[3]);
  for (; i < end; ++i) one(i, acc[0]);
  FirstHalf f{0.0, std::numeric_limits<double>::infinity(), 0.0, 0.0};
  for (const Sums& u : acc) {
    alignas(32) double l[4], s[4], c4[4], x4[4];
    _mm256_store_pd(l, u.largest), _mm256_store_pd(s, u.smallest), _mm256_store_pd(c4, u.check);
    _mm256_store_pd(x4, u.positions);
    f.max_speed_sq = std::max(f.max_speed_sq, l[0]);
    f.min_radius = std::min(f.min_radius, s[0]);
    f.owed_check += c4[0] + c4[1] + c4[2] + c4[3];
    f.position_check += x4[0] + x4[1] + x4[2];
  }
  return f;
}

// Each form as its own function, as a step calls it (inlined into the timing loop, the compiler
// may schedule either differently).
__attribute__((noinline)) FirstHalf nineteenth(double* P, double* FR, std::size_t c, std::size_t e, double owed,
                                               double half, double dt, double factor, double gb, double gbr) {
  return one_per_vector<true, true>(P, FR, c, e, owed, half, dt, factor, gb, gbr);
}
__attribute__((noinline)) FirstHalf engine(double* P, double* FR, std::size_t c, std::size_t e, double owed, double half,
                                           double dt, double factor, double gb, double gbr) {
  return swell::particle_rows::rows_first_half<true, true>(P, FR, c, e, owed, half, dt, factor, gb, gbr);
}

struct Rows {
  std::vector<double> storage;
  double *particles, *forces;
  explicit Rows(std::size_t n) : storage(20 * n + 8) {
    double* a = storage.data() + (8 - reinterpret_cast<std::uintptr_t>(storage.data()) / 8 % 8) % 8;
    particles = a, forces = a + 12 * n;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = static_cast<double>(i);
      for (std::size_t f = 0; f < 10; ++f) particles[12 * i + f] = 1e-3 * static_cast<double>(f + 1) + 1e-7 * d;
      particles[12 * i + 10] = 1.0 + 1e-3 * d, particles[12 * i + 11] = 2.0 + 1e-3 * d;
      for (std::size_t f = 0; f < 6; ++f) forces[8 * i + f] = 1e-3 * static_cast<double>((f + 1) * (i % 7));
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 1728;
  if (n == 0) {
    std::fprintf(stderr, "usage: first_half_rows [N > 0]\n");
    return 2;
  }
  constexpr int kSteps = 200, kRounds = 101;
  constexpr double owed = 0.5e-3, half = 0.5e-3, dt = 1e-3, factor = 1.0 + 1e-9, gb = 0.1, gbr = 0.1;
  Rows before(n), now(n);
  std::vector<double> us_before, us_now;
  FirstHalf f_before{}, f_now{};
  for (int r = 0; r < kRounds; ++r)
    for (int k = 0; k < 2; ++k) {
      const bool old_form = (r + k) % 2 == 0;
      Rows& rows = old_form ? before : now;
      const auto t0 = std::chrono::steady_clock::now();
      for (int s = 0; s < kSteps; ++s)
        for (std::size_t c = 0; c < n; c += 256) {
          const std::size_t e = std::min(n, c + 256);
          if (old_form)
            f_before = nineteenth(rows.particles, rows.forces, c, e, owed, half, dt, factor, gb, gbr);
          else
            f_now = engine(rows.particles, rows.forces, c, e, owed, half, dt, factor, gb, gbr);
        }
      const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / kSteps;
      (old_form ? us_before : us_now).push_back(us);
    }
  std::sort(us_before.begin(), us_before.end());
  std::sort(us_now.begin(), us_now.end());
  const bool same = std::memcmp(before.particles, now.particles, 20 * n * sizeof(double)) == 0 &&
                    f_before.max_speed_sq == f_now.max_speed_sq && f_before.min_radius == f_now.min_radius;
  std::printf("N = %zu: one particle a vector %.3f us a step, two particles a vector %.3f us, ratio %.3f; %s\n", n,
              us_before[kRounds / 2], us_now[kRounds / 2], us_before[kRounds / 2] / us_now[kRounds / 2],
              same ? "the same bits" : "NOT the same bits");
  return same ? 0 : 1;
}
#else
int main() {
  std::fprintf(stderr, "first_half_rows: the rows' loops need an AVX2 build\n");
  return 2;
}
#endif

// The engine's first half step on particles in rows (particle_rows::rows_first_half, in an
// AVX-512 build one particle a 512-bit vector) against its AVX2 form (two particles a 256-bit
// vector, the twentieth session's): the same operations lane by lane, so both must give the same
// bits, which the program checks. N = 1728 (or the argument) particles in chunks of 256 as a step
// takes them, the growth step with the owed kick (a run's common case), 101 rounds of 200 steps
// alternating, medians. docs/benchmarks.md, "Twenty-first session".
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

#if defined(__AVX512F__)
namespace {

using swell::particle_rows::FirstHalf;

// Each form as its own function, as a step calls it (inlined into the timing loop, the compiler
// may schedule either differently).
__attribute__((noinline)) FirstHalf two_a_vector(double* P, double* FR, std::size_t c, std::size_t e, double owed,
                                                 double half, double dt, double factor, double gb, double gbr) {
  return swell::particle_rows::rows_first_half_avx2<true, true>(P, FR, c, e, owed, half, dt, factor, gb, gbr);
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
            f_before = two_a_vector(rows.particles, rows.forces, c, e, owed, half, dt, factor, gb, gbr);
          else
            f_now = engine(rows.particles, rows.forces, c, e, owed, half, dt, factor, gb, gbr);
        }
      const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / kSteps;
      (old_form ? us_before : us_now).push_back(us);
    }
  std::sort(us_before.begin(), us_before.end());
  std::sort(us_now.begin(), us_now.end());
  const bool same = std::memcmp(before.particles, now.particles, 20 * n * sizeof(double)) == 0 &&
                    f_before.speed_sq_bound() == f_now.speed_sq_bound();
  std::printf("N = %zu: two particles a 256-bit vector %.3f us a step, one a 512-bit vector (the engine's) %.3f us, ratio %.3f; %s\n", n,
              us_before[kRounds / 2], us_now[kRounds / 2], us_before[kRounds / 2] / us_now[kRounds / 2],
              same ? "the same bits" : "NOT the same bits");
  return same ? 0 : 1;
}
#else
int main() {
  std::fprintf(stderr, "first_half_rows: compares the rows' AVX-512 loop with its AVX2 form, and needs an AVX-512 build\n");
  return 2;
}
#endif

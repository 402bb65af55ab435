// What the machine's 512-bit floating-point units can do: throughput (8 independent chains) and
// latency (one dependent chain) of vmulpd, vaddpd, vfmadd, vdivpd, vsqrtpd, in ns and in cycles
// of the core's clock, measured by a chain of dependent integer adds (one per cycle). The floor
// of the contact law in docs/benchmarks.md comes from these figures.
// Run: taskset -c 0 build/bench/simd_floor
#include <chrono>
#include <cstdint>
#include <cstdio>

#include "cycle_clock.hpp"

#if defined(__AVX512F__)
#include <immintrin.h>

namespace {

using swell::bench::ns_per_cycle;
using swell::bench::seconds_since;

volatile double sink;

double lane_sum(__m512d v) {  // _mm512_reduce_add_pd draws a spurious -Wuninitialized from GCC 12
  alignas(64) double lanes[8];
  _mm512_store_pd(lanes, v);
  double s = 0.0;
  for (double l : lanes) s += l;
  return s;
}

template <class Op>
void report(const char* name, Op op, double cycle_ns) {
  const std::int64_t n = 20000000;
  __m512d a[8];
  for (int c = 0; c < 8; ++c) a[c] = _mm512_set1_pd(1.1 + 0.1 * c);
  auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t i = 0; i < n; ++i) {
    a[0] = op(a[0]), a[1] = op(a[1]), a[2] = op(a[2]), a[3] = op(a[3]);
    a[4] = op(a[4]), a[5] = op(a[5]), a[6] = op(a[6]), a[7] = op(a[7]);
  }
  const double throughput = seconds_since(t0) * 1e9 / (8.0 * static_cast<double>(n));
  __m512d b = _mm512_set1_pd(1.3);
  t0 = std::chrono::steady_clock::now();
  for (std::int64_t i = 0; i < n; ++i) b = op(b);
  const double latency = seconds_since(t0) * 1e9 / static_cast<double>(n);
  double s = lane_sum(b);
  for (const __m512d& v : a) s += lane_sum(v);
  sink = s;
  std::printf("%-8s %8.3f ns %6.2f cycles per op (8 chains)  %8.3f ns %6.2f cycles latency\n", name, throughput,
              throughput / cycle_ns, latency, latency / cycle_ns);
}

}  // namespace

int main() {
  const double cycle_ns = ns_per_cycle();
  std::printf("clock: %.2f GHz (dependent integer adds)\n", 1.0 / cycle_ns);
  // Each operation keeps its values near 1, so that none becomes subnormal or infinite.
  const __m512d near_one = _mm512_set1_pd(1.0000001), shift = _mm512_set1_pd(0.5);
  report("vmulpd", [&](__m512d x) { return _mm512_mul_pd(x, near_one); }, cycle_ns);
  report("vaddpd", [&](__m512d x) { return _mm512_add_pd(x, near_one); }, cycle_ns);
  report("vfmadd", [&](__m512d x) { return _mm512_fmadd_pd(x, near_one, near_one); }, cycle_ns);
  report("vdivpd", [&](__m512d x) { return _mm512_div_pd(near_one, x); }, cycle_ns);
  // Masked with an explicit source: the unmasked intrinsic draws a spurious GCC 12 warning.
  report("vsqrtpd", [&](__m512d x) { const __m512d y = _mm512_add_pd(x, shift); return _mm512_mask_sqrt_pd(y, 0xFF, y); },
         cycle_ns);
  std::printf("(vsqrtpd includes one vaddpd: subtract its latency)\n");
}
#else
int main() {
  std::puts("simd_floor: built without AVX-512 (SWELL_NATIVE=OFF or no AVX-512 on the build machine)");
}
#endif

// Contact-kernel throughput, reference vs template law (SIMD), in contacts per second.
// Run: build/bench/bench_kernels --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>
#include <xsimd/xsimd.hpp>

#include "swell/kernels/contact_loop.hpp"
#include "swell/kernels/packed.hpp"
#include "swell/kernels/reference.hpp"

using namespace swell::kernels;

namespace {

template <class T>
using Aligned64 = xsimd::aligned_allocator<T, 64>;

// m touching pairs of distinct particles with random normals, overlaps up to delta*,
// velocities and springs: the dense phase's mix of sticking and sliding contacts.
struct Contacts {
  std::vector<double> p[10];
  std::vector<std::int32_t> i, j;
  std::vector<double> h[10], out[11];
  std::vector<std::uint8_t> flags;
  explicit Contacts(std::size_t m) {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (auto& v : p) v.resize(2 * m);
    for (auto& v : h) v.assign(m, 0.0);
    for (auto& v : out) v.assign(m, 0.0);
    flags.assign(m, 0);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t a = 2 * k, b = a + 1;
      i.push_back(static_cast<std::int32_t>(a));
      j.push_back(static_cast<std::int32_t>(b));
      double n[3] = {u(rng), u(rng), u(rng)};
      const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const double r = 1e-3, delta = 5e-5 * (0.5 + 0.5 * u(rng));
      for (int c = 0; c < 3; ++c) {
        p[c][b] = 0.5 + 0.1 * u(rng);
        p[c][a] = p[c][b] + (2 * r - delta) * n[c] / nn;
        p[3 + c][a] = 0.01 * u(rng), p[3 + c][b] = 0.01 * u(rng);
        p[6 + c][a] = 10 * u(rng), p[6 + c][b] = 10 * u(rng);
      }
      p[9][a] = p[9][b] = r;
      h[0][k] = delta * 1.2;
      for (int c = 1; c < 10; ++c) h[c][k] = 1e-7 * u(rng);
    }
    block();
  }
  ParticleView particles() const {
    return {p[0].data(), p[1].data(), p[2].data(), p[3].data(), p[4].data(), p[5].data(), p[6].data(), p[7].data(), p[8].data(), p[9].data()};
  }
  PairView pairs() const { return {i.data(), j.data()}; }
  // The history and the results as the loops keep them (kernels/arrays.hpp), made from h.
  std::vector<double, Aligned64<double>> history_blocks, result_blocks;
  void block() {
    const std::size_t m = flags.size();
    history_blocks.assign(blocked_size(m), 0.0), result_blocks.assign(blocked_size(m), 0.0);
    for (std::size_t k = 0; k < m; ++k)
      for (std::size_t f = 0; f < kBlockFields; ++f) history_blocks[blocked_index(k, f)] = h[f][k];
  }
  HistoryView history() { return blocked_history(history_blocks.data()); }
  PairResultView results() { return blocked_results(result_blocks.data(), out[10].data(), flags.data()); }
};

ContactParams params() {
  ContactParams c;
  c.sliding.mu_static = c.sliding.mu_dynamic = 0.5;
  return c;
}

void BM_ReferenceKernel(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  Contacts c(m);
  const ContactParams p = params();
  for (auto _ : state) {
    reference::contact_loop(c.particles(), c.pairs(), c.history(), c.results(), 0, m, 1.0, p, 1e-7);
    benchmark::ClobberMemory();
  }
  state.counters["contacts/s"] = benchmark::Counter(static_cast<double>(m), benchmark::Counter::kIsIterationInvariantRate);
}

// The SIMD loop over the m contacts of `c`, their particles read from a packed copy (packed once,
// outside the timing; its cost per step is BM_PackParticles) or gathered from the arrays.
void time_simd_kernel(benchmark::State& state, Contacts& c, std::size_t m, SimdArch arch, bool use_packed) {
  const ContactParams p = params();
  std::vector<double, Aligned64<double>> packed(kPackedStride * c.p[0].size());
  ParticleView particles = c.particles();
  if (use_packed) {
    pack_particles(particles, c.p[0].size(), packed.data());
    particles.packed = packed.data();
  }
  for (auto _ : state) {
    contact_loop_simd(arch, particles, c.pairs(), c.history(), c.results(), 0, m, 1.0, p, 1e-7);
    benchmark::ClobberMemory();
  }
  state.counters["contacts/s"] = benchmark::Counter(static_cast<double>(m), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SimdKernel(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  const auto arch = static_cast<SimdArch>(state.range(1));
  if (!simd_available(arch)) {
    state.SkipWithError("architecture not compiled in");
    return;
  }
  Contacts c(m);
  // range(2) = 1: particles read from the packed copy, 0: gathered from the arrays.
  const bool use_packed = state.range(2) != 0;
  time_simd_kernel(state, c, m, arch, use_packed);
  state.SetLabel(std::string(simd_name(arch)) + (use_packed ? " packed" : " gathers"));
}

// The packed kernel on lists too long for the caches. range(1) = 0: every pair has its own two
// particles, so a pair streams its particles' rows, history and results (about 530 bytes);
// 1: all pairs share the particles of the first 512 pairs (in L1/L2), so only the pairs'
// history and results stream. Tells which of the two costs a large system its flat time per
// particle-step (docs/benchmarks.md, "Time per particle-step at nu = 0.64").
void BM_SimdKernelLong(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  Contacts c(m);
  if (state.range(1) != 0)
    for (std::size_t k = 0; k < m; ++k) c.i[k] = static_cast<std::int32_t>(2 * (k % 512)), c.j[k] = c.i[k] + 1;
  time_simd_kernel(state, c, m, SimdArch::Best, true);
  state.SetLabel(state.range(1) != 0 ? "512 pairs' particles" : "own particles");
}

// The same with OpenMP threads over batch-aligned chunks, as the engine splits the pairs.
void BM_SimdKernelThreads(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  Contacts c(m);
  const ContactParams p = params();
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const auto count = static_cast<std::size_t>(omp_get_num_threads());
      const std::size_t blocks = (m + 7) / 8;
      contact_loop_simd(SimdArch::Best, c.particles(), c.pairs(), c.history(), c.results(),
                        std::min(m, 8 * (blocks * t / count)), std::min(m, 8 * (blocks * (t + 1) / count)), 1.0, p,
                        1e-7);
    }
    benchmark::ClobberMemory();
  }
  state.counters["contacts/s"] = benchmark::Counter(static_cast<double>(m), benchmark::Counter::kIsIterationInvariantRate);
}

// Packing N particles for the contact loop, once per step.
void BM_PackParticles(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  Contacts c((m + 1) / 2);
  const std::size_t n = c.p[0].size();
  std::vector<double, Aligned64<double>> packed(kPackedStride * n);
  for (auto _ : state) {
    pack_particles(c.particles(), n, packed.data());
    benchmark::ClobberMemory();
  }
  state.counters["particles/s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_PackParticles)->Arg(1728);
BENCHMARK(BM_SimdKernelThreads)->Args({7000, 1})->Args({7000, 2})->UseRealTime();
BENCHMARK(BM_ReferenceKernel)->Arg(7000);
BENCHMARK(BM_SimdKernelLong)->ArgsProduct({{1000, 7000, 50000, 400000}, {0, 1}});
// 64 contacts (what the kernel reads and writes: 128 packed rows, histories and results, about
// 23 kB) stay in L1; 7000 (about 2.5 MB) do not fit in L2. With the history and results in twenty
// arrays the 7000 case took about 1.2 times as long as in blocks of eight pairs, the 64 case
// about the same (docs/benchmarks.md, "Thirtieth session"): the kernel did wait on memory there.
BENCHMARK(BM_SimdKernel)
    ->Args({64, static_cast<int>(SimdArch::Best), 1})
    ->Args({7000, static_cast<int>(SimdArch::Best), 0})
    ->Args({7000, static_cast<int>(SimdArch::Best), 1})
    ->Args({7000, static_cast<int>(SimdArch::Avx2), 0})
    ->Args({7000, static_cast<int>(SimdArch::Avx2), 1})
    ->Args({7000, static_cast<int>(SimdArch::Avx512), 0})
    ->Args({7000, static_cast<int>(SimdArch::Avx512), 1});
BENCHMARK_MAIN();

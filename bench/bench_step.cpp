// One full time step of the swelling run at N = 1728 (paper case) in the dilute start.
// Run: build/bench/bench_step --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <memory>

#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"

using namespace swell;

namespace {

// The dilute state: the lattice with its random velocities after 2000 steps (first impacts
// have formed the adhesive pairs; nu = 0.058).
Simulation& dilute(KernelKind kernel) {
  static std::unique_ptr<Simulation> sims[4];
  auto& s = sims[static_cast<int>(kernel)];
  if (!s) {
    s = std::make_unique<Simulation>(parse_config("", {"sliding.mu=0.01"}), kernel);
    for (int k = 0; k < 2000; ++k) s->step();
  }
  return *s;
}

void BM_StepDilute(benchmark::State& state) {
  const auto kernel = static_cast<KernelKind>(state.range(0));
  Simulation sim = dilute(kernel);  // a copy: every repetition starts from the same state
  for (auto _ : state) sim.step();
  state.SetLabel(kernel_name(kernel));
  state.counters["contacts"] = static_cast<double>(sim.sample().contacts);
  state.counters["pairs"] = static_cast<double>(sim.pairs().size());
}

}  // namespace

BENCHMARK(BM_StepDilute)->Arg(static_cast<int>(KernelKind::Reference))->Arg(static_cast<int>(KernelKind::Simd))->MinTime(2.0);
BENCHMARK_MAIN();

// One full time step of the swelling run (paper case, N = 1728 unless the state says otherwise):
//  - BM_StepDilute: the dilute start, made in-process (2000 steps after the lattice start);
//  - BM_StepState/<state>/<kernel>/<threads>: from a state file (a run's HDF5 with /final), by
//    default bench/peers/states/{dilute,loose,dense}.h5 made by bench/peers/make_states.sh, or the
//    files named in SWELL_STATES (space separated). The state's own config is used, and the
//    growth continues from the state's solid fraction towards 0.75 (a state at 0.75 relaxes).
//    SWELL_SPLIT_PAIRS=M splits pair lists of at least M pairs in two parts (default
//    Simulation::kSplitPairs), so that the threads:2 runs of a small state use two threads.
//    SWELL_PARTICLE_ROWS=0 keeps the particles in the arrays (Simulation::set_particle_rows),
//    for comparing one binary both ways (bench/ab_steps.sh with a wrapper script).
//    SWELL_OWNER_SPLIT=always|never|measured sets Simulation::set_owner_split for threads:2
//    (default measured: the split or one thread, whichever the step times favour).
//    SWELL_STEP_MIN_TIME=S runs each repetition of a state's step for S seconds (default 1),
//    for the many short repetitions of bench/ab_min.sh.
// Run: build/bench/bench_step --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include "bench_states.hpp"
#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"

using namespace swell;
using swell::bench::from_state;
using swell::bench::tiled;

namespace {

// Steps as a run takes them: in batches of 256 (each an iteration count of 256), with the
// kicks fused between the steps of a batch, as the runner's Simulation::advance does between
// two looks at the progress clock. Times are per step.
void run_steps(benchmark::State& state, Simulation& sim) {
  constexpr benchmark::IterationCount kBatch = 256;
  while (state.KeepRunningBatch(kBatch)) sim.advance(kBatch);
}

Simulation& dilute(KernelKind kernel) {
  static std::map<int, std::unique_ptr<Simulation>> sims;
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
  run_steps(state, sim);
  state.SetLabel(kernel_name(kernel));
  state.counters["contacts"] = static_cast<double>(sim.sample().contacts);
  state.counters["pairs"] = static_cast<double>(sim.pairs().size());
}

void BM_StepState(benchmark::State& state, std::string path, KernelKind kernel, int threads) {
  static std::map<std::string, std::unique_ptr<Simulation>> cache;
  auto& cached = cache[path + kernel_name(kernel)];
  if (!cached) cached = from_state(path, kernel);
  Simulation sim = *cached;
  sim.set_threads(threads);
  if (const char* split = std::getenv("SWELL_SPLIT_PAIRS")) sim.set_split_pairs(std::strtoull(split, nullptr, 10));
  if (const char* rows = std::getenv("SWELL_PARTICLE_ROWS")) sim.set_particle_rows(std::string(rows) != "0");
  if (const char* split = std::getenv("SWELL_OWNER_SPLIT")) {
    const std::string mode = split;
    sim.set_owner_split(mode == "always"  ? Simulation::OwnerSplit::Always
                        : mode == "never" ? Simulation::OwnerSplit::Never
                                          : Simulation::OwnerSplit::Measured);
  }
  run_steps(state, sim);
  state.SetLabel(std::filesystem::path(path).stem().string() + " " + kernel_name(kernel));
  const Sample s = sim.sample();
  state.counters["N"] = static_cast<double>(sim.particles().size());
  state.counters["nu"] = s.volume_fraction;
  state.counters["contacts"] = static_cast<double>(s.contacts);
  state.counters["pairs"] = static_cast<double>(sim.pairs().size());
  state.counters["split"] = static_cast<double>(sim.owner_steps()) / static_cast<double>(state.iterations());
}

// Time per particle-step at nu = 0.64 for N = 1728 copies^3 (copies = 1, 2, 4).
void BM_StepScaling(benchmark::State& state, std::string path, int copies, int threads) {
  static std::map<std::string, std::unique_ptr<Simulation>> cache;
  auto& cached = cache[path + std::to_string(copies)];
  if (!cached) cached = tiled(*from_state(path, KernelKind::Simd), copies);
  Simulation sim = *cached;
  sim.set_threads(threads);
  run_steps(state, sim);
  const auto n = static_cast<double>(sim.particles().size());
  state.counters["N"] = n;
  state.counters["ns/particle-step"] =
      benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["contacts"] = static_cast<double>(sim.sample().contacts);
}

// Cell list and pair-list build (with the sort by key) for the particles of a state.
void BM_PairListBuild(benchmark::State& state, std::string path) {
  auto sim = from_state(path, KernelKind::Simd);
  const Particles& p = sim->particles();
  const double r_max = *std::max_element(p.radius.begin(), p.radius.end());
  PairList list;
  for (auto _ : state) list.build(p, sim->config().system.box_length, sim->config().neighbor.skin * r_max);
  state.counters["pairs"] = static_cast<double>(list.size());
}

void register_states() {
  // SWELL_STEP_MIN_TIME: seconds per repetition of a state's step (default 1), shorter for the
  // many repetitions of bench/ab_min.sh.
  double min_time = 1.0;
  if (const char* env = std::getenv("SWELL_STEP_MIN_TIME")) min_time = std::strtod(env, nullptr);
  std::vector<std::string> paths;
  if (const char* env = std::getenv("SWELL_STATES")) {
    std::istringstream in(env);
    for (std::string p; in >> p;) paths.push_back(p);
  } else {
    for (const char* name : {"dilute", "loose", "dense"}) {
      const auto p = std::filesystem::path(SWELL_SOURCE_DIR) / "bench" / "peers" / "states" / (std::string(name) + ".h5");
      if (std::filesystem::exists(p)) paths.push_back(p.string());
    }
  }
  for (const auto& path : paths) {
    const std::string stem = std::filesystem::path(path).stem().string();
    for (auto [kernel, threads] : {std::pair{KernelKind::Simd, 1}, std::pair{KernelKind::Simd, 2},
                                   std::pair{KernelKind::Reference, 1}}) {
      const std::string name = "BM_StepState/" + stem + "/" + kernel_name(kernel) + "/threads:" + std::to_string(threads);
      benchmark::RegisterBenchmark(name.c_str(), BM_StepState, path, kernel, threads)
          ->MinTime(min_time)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("BM_PairListBuild/" + stem).c_str(), BM_PairListBuild, path)->UseRealTime();
    if (stem == "dense")
      // copies = 10 is the large-system case of docs/benchmarks.md (N = 1.728e6 > 1e6).
      for (int copies : {1, 2, 4, 10})
        for (int threads : {1, 2}) {
          const std::string name = "BM_StepScaling/N:" + std::to_string(1728 * copies * copies * copies) +
                                   "/threads:" + std::to_string(threads);
          benchmark::RegisterBenchmark(name.c_str(), BM_StepScaling, path, copies, threads)
              ->MinTime(copies >= 4 ? 3.0 : 1.0)
              ->UseRealTime();
        }
  }
}

}  // namespace

BENCHMARK(BM_StepDilute)->Arg(static_cast<int>(KernelKind::Reference))->Arg(static_cast<int>(KernelKind::Simd))->MinTime(2.0);

int main(int argc, char** argv) {
  register_states();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

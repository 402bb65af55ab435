// One full time step of the swelling run (paper case, N = 1728 unless the state says otherwise):
//  - BM_StepDilute: the dilute start, made in-process (2000 steps after the lattice start);
//  - BM_StepState/<state>/<kernel>/<threads>: from a state file (a run's HDF5 with /final), by
//    default bench/peers/states/{dilute,dense}.h5 made by bench/peers/make_states.sh, or the
//    files named in SWELL_STATES (space separated). The state's own config is used, and the
//    growth continues from the state's solid fraction towards 0.75.
// Run: build/bench/bench_step --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include "swell/engine/config.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/engine/state_file.hpp"

using namespace swell;

namespace {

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
  for (auto _ : state) sim.step();
  state.SetLabel(kernel_name(kernel));
  state.counters["contacts"] = static_cast<double>(sim.sample().contacts);
  state.counters["pairs"] = static_cast<double>(sim.pairs().size());
}

// A Simulation at the state of `path`, with the config stored in the file.
std::unique_ptr<Simulation> from_state(const std::string& path, KernelKind kernel) {
  std::string config_text;
  {
    h5::Handle file = h5::open_file(path);
    config_text = h5::read_attribute_string(file.get(), "config");
  }
  auto sim = std::make_unique<Simulation>(parse_config(config_text, {"growth.target_volume_fraction=0.75"}), kernel);
  load_final_state(*sim, path, Phase::Growth);
  return sim;
}

void BM_StepState(benchmark::State& state, std::string path, KernelKind kernel, int threads) {
  static std::map<std::string, std::unique_ptr<Simulation>> cache;
  auto& cached = cache[path + kernel_name(kernel)];
  if (!cached) cached = from_state(path, kernel);
  Simulation sim = *cached;
  sim.set_threads(threads);
  for (auto _ : state) sim.step();
  state.SetLabel(std::filesystem::path(path).stem().string() + " " + kernel_name(kernel));
  const Sample s = sim.sample();
  state.counters["N"] = static_cast<double>(sim.particles().size());
  state.counters["nu"] = s.volume_fraction;
  state.counters["contacts"] = static_cast<double>(s.contacts);
  state.counters["pairs"] = static_cast<double>(sim.pairs().size());
}

void register_states() {
  std::vector<std::string> paths;
  if (const char* env = std::getenv("SWELL_STATES")) {
    std::istringstream in(env);
    for (std::string p; in >> p;) paths.push_back(p);
  } else {
    for (const char* name : {"dilute", "dense"}) {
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
          ->MinTime(1.0)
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

#include "run_command.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "swell/engine/config.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/memory_estimate.hpp"
#include "swell/engine/run_output.hpp"
#include "swell/engine/runner.hpp"
#include "swell/engine/simulation.hpp"

namespace swell {
const char* const kVersionString = kVersion;
}

namespace swell::cli {
namespace {

std::atomic<int> g_stop{0};
extern "C" void on_signal(int signal) { g_stop.store(signal); }

std::string default_output(const std::string& config) {
  return std::filesystem::path(config).stem().string() + ".h5";
}

void print_progress(const Progress& p) {
  const Sample& s = p.last;
  std::string eta = p.seconds_left < 0 ? "?" : fmt::format("{:.0f} s", p.seconds_left);
  std::fprintf(stderr, "%s\n",
               fmt::format("[{:7.1f} s] {:<10} t={:<9.4g} nu={:.4f} p={:<10.4g} p~={:<10.4g} Z={:<6.3f} "
                           "{:.3g} steps/s  left ~{}",
                           p.wall_seconds, phase_name(p.phase), s.time, s.volume_fraction, s.pressure,
                           s.pressure_dimensionless, s.coordination, p.steps_per_second, eta)
                   .c_str());
}

}  // namespace

int run_command(const RunArgs& args) {
  Config config;
  std::string source;
  KernelKind kernel;
  const std::string out_path = args.output.empty() ? default_output(args.config) : args.output;
  try {
    source = read_text_file(args.config);
    config = parse_config(source, args.overrides, args.config);
    check_memory(config);  // before anything large is allocated
    kernel = parse_kernel_kind(args.kernel);
    if (std::filesystem::exists(out_path) && !args.force)
      throw ConfigError(fmt::format("output file '{}' exists: choose another with -o or pass --force to overwrite",
                                    out_path));
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  const int threads = args.threads > 0 ? args.threads : omp_get_num_procs();
  omp_set_num_threads(threads);

  RunMetadata meta{source, args.config, args.overrides, args.kernel, threads};
  RunResult result;
  try {
    Simulation sim(config, kernel);
    sim.set_threads(threads);
    RunOutput output(out_path, config, meta);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    RunOptions options;
    options.stop_signal = &g_stop;
    if (!args.quiet) {
      options.on_progress = print_progress;
      std::fprintf(stderr, "swell: N = %lld, nu0 = %.5f -> %.4f, dt0 = %.4g us, output %s\n",
                   static_cast<long long>(config.particle_count()), config.initial_volume_fraction(),
                   config.growth.target_volume_fraction, sim.next_dt(), out_path.c_str());
    }
    result = run(sim, &output, options);
    const Sample& s = result.last;
    std::printf("%s", fmt::format("status      {}\n"
                                  "output      {}\n"
                                  "steps       {}\n"
                                  "time        {:.6g} us\n"
                                  "wall time   {:.2f} s ({:.3g} steps/s)\n"
                                  "nu          {:.6f}\n"
                                  "e           {:.6f}\n"
                                  "p           {:.6g} (1e8 Pa)\n"
                                  "p~ = p d/k1 {:.6g}\n"
                                  "Z           {:.4f}\n"
                                  "Z*          {:.4f}\n",
                                  result.status, out_path, s.step, s.time, result.wall_seconds,
                                  static_cast<double>(s.step) / std::max(result.wall_seconds, 1e-9),
                                  s.volume_fraction, s.void_ratio, s.pressure, s.pressure_dimensionless,
                                  s.coordination, s.coordination_nonrattler)
                          .c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  if (result.status == "failed") {
    std::fprintf(stderr, "swell: numerical failure: %s (the file %s holds the run up to here)\n",
                 result.message.c_str(), out_path.c_str());
    return 3;
  }
  if (result.status == "interrupted") {
    std::fprintf(stderr, "swell: %s; %s closed\n", result.message.c_str(), out_path.c_str());
    return 128 + result.signal;
  }
  return 0;
}

}  // namespace swell::cli

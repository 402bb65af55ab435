#include "run_command.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <cstdio>
#include <filesystem>

#include "session.hpp"
#include "swell/engine/checkpoint.hpp"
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

std::string default_output(const std::string& config) {
  return std::filesystem::path(config).stem().string() + ".h5";
}

}  // namespace

int run_command(const RunArgs& args) {
  Config config;
  std::string source;
  KernelKind kernel;
  const std::string out_path = args.output.empty() ? default_output(args.config) : args.output;
  const std::string checkpoint_path = args.checkpoint.empty() ? default_checkpoint_path(out_path) : args.checkpoint;
  try {
    source = read_text_file(args.config);
    config = parse_config(source, args.overrides, args.config);
    check_memory(config);  // before anything large is allocated
    kernel = parse_kernel_kind(args.kernel);
    if (std::filesystem::exists(out_path) && !args.force)
      throw ConfigError(fmt::format("output file '{}' exists: choose another with -o or pass --force to overwrite",
                                    out_path));
    if (!(args.checkpoint_every >= 0.0) && args.checkpoint_every != kDefaultCheckpointEvery)
      throw ConfigError(fmt::format("--checkpoint-every {} must be >= 0 (0: no checkpoints)", args.checkpoint_every));
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  const int threads = args.threads > 0 ? args.threads : omp_get_num_procs();
  omp_set_num_threads(threads);

  RunMetadata meta{source, args.config, args.overrides, args.kernel, threads};
  try {
    Simulation sim(config, kernel);
    sim.set_threads(threads);
    RunOutput output(out_path, config, meta);
    Session session;
    session.output_path = out_path;
    session.checkpoint_path = checkpoint_path;
    session.quiet = args.quiet;
    session.keep_checkpoint = args.keep_checkpoint;
    CheckpointRun& run = session.run;
    run.config_source = source;
    run.config_file = args.config;
    run.overrides = args.overrides;
    run.kernel = kernel_name(kernel);
    run.checkpoint_interval =
        args.checkpoint_every == kDefaultCheckpointEvery ? default_checkpoint_interval(config) : args.checkpoint_every;
    run.output_path = std::filesystem::absolute(out_path).string();
    run.output_run_id = output.run_id();
    if (!args.quiet)
      std::fprintf(stderr, "swell: N = %lld, nu0 = %.5f -> %.4f, dt0 = %.4g us, output %s%s\n",
                   static_cast<long long>(config.particle_count()), config.initial_volume_fraction(),
                   config.growth.target_volume_fraction, sim.next_dt(), out_path.c_str(),
                   run.checkpoint_interval > 0.0
                       ? fmt::format(", checkpoint {} every {:.4g} us", checkpoint_path, run.checkpoint_interval).c_str()
                       : "");
    return drive(sim, output, session, nullptr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
}

}  // namespace swell::cli

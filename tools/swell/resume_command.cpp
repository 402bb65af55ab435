// `swell resume CHECKPOINT.h5 [-o OUT.h5]`: continues a checkpointed run bitwise, in the file the
// run wrote (rows after the checkpoint are dropped and written again) or in a new file.
#include <fmt/format.h>
#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "run_command.hpp"
#include "session.hpp"
#include "swell/engine/checkpoint.hpp"
#include "swell/engine/hdf5_file.hpp"

namespace swell::cli {
namespace fs = std::filesystem;
namespace {

// Refuses to continue into a file that is not the one this checkpoint's run wrote.
void check_own_output(const Checkpoint& c, bool force) {
  const std::string& path = c.run.output_path;
  if (!fs::exists(path))
    throw ConfigError(fmt::format("the run's output file '{}' is missing: give a new one with -o", path));
  h5::Handle file = h5::open_file(path);
  const hid_t f = file.get();
  const auto text = [&](const char* name) {
    return h5::has_attribute(f, name) ? h5::read_attribute_string(f, name) : std::string();
  };
  if (text("creator") != "swell" || text("run_id") != c.run.output_run_id)
    throw ConfigError(fmt::format("'{}' is not the output file of this checkpoint's run (run_id differs): "
                                  "continue in a new file with -o",
                                  path));
  if (text("version") != kVersion)
    throw ConfigError(fmt::format("'{}' was written by swell {}, this is swell {}", path, text("version"), kVersion));
  h5::Handle summary = h5::open_group(f, "summary");
  const std::string status = h5::read_attribute_string(summary.get(), "status");
  if (status == "completed" && !force)
    throw ConfigError(fmt::format("'{}' holds a completed run: pass --force to compute its end again from the "
                                  "checkpoint, or continue in a new file with -o",
                                  path));
}

}  // namespace

int resume_command(const ResumeArgs& args) {
  Checkpoint c;
  std::unique_ptr<RunOutput> output;
  Session session;
  const int threads = args.threads > 0 ? args.threads : omp_get_num_procs();
  try {
    c = read_checkpoint(args.checkpoint);
    if (!(args.checkpoint_every >= 0.0) && args.checkpoint_every != kDefaultCheckpointEvery)
      throw ConfigError(fmt::format("--checkpoint-every {} must be >= 0 (0: no checkpoints)", args.checkpoint_every));
    session.run = c.run;
    if (args.checkpoint_every != kDefaultCheckpointEvery) session.run.checkpoint_interval = args.checkpoint_every;
    session.checkpoint_path = fs::absolute(args.checkpoint).string();
    session.quiet = args.quiet;
    session.keep_checkpoint = args.keep_checkpoint;
    const std::int64_t samples = c.run.runner.samples;
    if (args.output.empty()) {
      check_own_output(c, args.force);
      session.output_path = c.run.output_path;
      output = RunOutput::reopen(session.output_path, static_cast<std::size_t>(samples - c.run.output_first_sample));
    } else {
      if (fs::exists(args.output) && !args.force)
        throw ConfigError(fmt::format("output file '{}' exists: choose another with -o or pass --force to overwrite",
                                      args.output));
      session.output_path = args.output;
      RunMetadata meta{c.run.config_source, c.run.config_file, c.run.overrides, c.run.kernel, threads};
      output = std::make_unique<RunOutput>(args.output, c.config, meta);
      output->mark_resumed(session.checkpoint_path, samples);
      session.run.output_path = fs::absolute(args.output).string();
      session.run.output_first_sample = samples;
    }
    session.run.output_run_id = output->run_id();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  omp_set_num_threads(threads);
  try {
    Simulation sim = restore_simulation(c);
    sim.set_threads(threads);
    if (!args.quiet)
      std::fprintf(stderr, "swell: resuming %s at t = %.6g us (step %lld, %s), output %s\n", args.checkpoint.c_str(),
                   sim.time(), static_cast<long long>(sim.step_count()), phase_name(sim.phase()),
                   session.output_path.c_str());
    return drive(sim, *output, session, &c.run.runner);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
}

}  // namespace swell::cli

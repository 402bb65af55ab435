// The swell command line: `swell run CONFIG.toml ...`, `swell resume CHECKPOINT.h5`,
// `swell sweep SWEEP.toml...`, `swell info OUT.h5`.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "info_command.hpp"
#include "run_command.hpp"
#include "sweep_command.hpp"
#include "swell/engine/config.hpp"

int main(int argc, char** argv) {
  CLI::App app{"swell: DEM swelling-pressure test of cohesive, frictional, rough, elasto-plastic spheres"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("swell ") + swell::kVersionString);

  swell::cli::RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "run a swelling case and write its HDF5 result");
  run_cmd->add_option("config", run.config, "config file (TOML; keys in docs/config.md)")->required();
  run_cmd->add_option("-o,--output", run.output, "output HDF5 file (default: CONFIG stem + .h5)");
  run_cmd->add_option("--set", run.overrides, "override a config key: section.key=value (repeatable)")
      ->allow_extra_args(false);  // one value per --set: a config file after it is the positional
  run_cmd->add_option("--threads", run.threads, "OpenMP threads (default: all cores)")->check(CLI::PositiveNumber);
  run_cmd->add_option("--kernel", run.kernel, "contact kernel: simd (default), reference, simd-avx2, simd-avx512")
      ->default_val("simd");
  run_cmd->add_flag("--quiet", run.quiet, "no progress reports on stderr");
  run_cmd->add_flag("--force", run.force, "overwrite an existing output file");
  run_cmd->add_option("--checkpoint-every", run.checkpoint_every,
                      "simulated time (us) between checkpoints; 0: none (default: 1/20 of the protocol)");
  run_cmd->add_option("--checkpoint", run.checkpoint, "checkpoint file (default: OUTPUT stem + .checkpoint.h5)");
  run_cmd->add_flag("--keep-checkpoint", run.keep_checkpoint, "keep the checkpoint when the run completes");

  swell::cli::ResumeArgs resume;
  CLI::App* resume_cmd = app.add_subcommand("resume", "continue a run from its checkpoint, bitwise as if never stopped");
  resume_cmd->add_option("checkpoint", resume.checkpoint, "checkpoint file written by swell run")->required();
  resume_cmd->add_option("-o,--output", resume.output,
                         "write the series from the checkpoint on into this new file (default: continue the run's file)");
  resume_cmd->add_option("--checkpoint-every", resume.checkpoint_every, "simulated time between checkpoints (default: the run's)");
  resume_cmd->add_option("--threads", resume.threads, "OpenMP threads (default: all cores)")->check(CLI::PositiveNumber);
  resume_cmd->add_flag("--quiet", resume.quiet, "no progress reports on stderr");
  resume_cmd->add_flag("--keep-checkpoint", resume.keep_checkpoint, "keep the checkpoint when the run completes");
  resume_cmd->add_flag("--force", resume.force, "overwrite an existing -o file, or recompute a completed run's end");

  std::string info_file;
  CLI::App* info_cmd = app.add_subcommand("info", "print the parameters and summary of a run's HDF5 file");
  info_cmd->add_option("file", info_file, "HDF5 file written by swell run")->required();

  swell::cli::SweepArgs sweep;
  CLI::App* sweep_cmd = app.add_subcommand("sweep", "run the cases of sweep files as parallel processes");
  sweep_cmd->add_option("sweeps", sweep.sweeps,
                        "sweep files (TOML: base, parameter, values, set); the cases of all run in one pool, and a "
                        "case with the same config as another is run once and its output copied")
      ->required();
  sweep_cmd
      ->add_option("-j,--jobs", sweep.jobs,
                   "cases run at once (default: one per core, or a few more where that keeps every core busy to "
                   "the end)")
      ->check(CLI::PositiveNumber);
  sweep_cmd->add_option("-o,--output-dir", sweep.output_dir,
                        "directory of the case files (default: out/SWEEP stem); with several sweep files, each "
                        "writes into DIR/SWEEP stem (default DIR: out)");
  sweep_cmd->add_option("--set", sweep.overrides, "override a config key in every case (repeatable)")
      ->allow_extra_args(false);
  sweep_cmd->add_option("--kernel", sweep.kernel, "contact kernel of every case")->default_val("simd");
  sweep_cmd->add_flag("--force", sweep.force, "rerun cases whose complete output exists");
  sweep_cmd->add_flag("--quiet", sweep.quiet, "no progress lines");

  CLI::App* keys_cmd = app.add_subcommand("keys", "print every config key with default and unit (Markdown)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (*run_cmd) return swell::cli::run_command(run);
  if (*resume_cmd) return swell::cli::resume_command(resume);
  if (*info_cmd) return swell::cli::info_command(info_file);
  if (*sweep_cmd) return swell::cli::sweep_command(sweep);
  if (*keys_cmd) {
    std::printf("%s", swell::cli::keys_markdown().c_str());
    return 0;
  }
  return 2;
}

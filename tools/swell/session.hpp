#pragma once
// What `swell run` and `swell resume` share once the Simulation and its output file exist:
// signals, progress, checkpoints, the summary on stdout and the exit code.
#include <string>

#include "swell/engine/checkpoint.hpp"
#include "swell/engine/run_output.hpp"
#include "swell/engine/runner.hpp"
#include "swell/engine/simulation.hpp"

namespace swell::cli {

struct Session {
  std::string output_path;
  std::string checkpoint_path;  // where checkpoints go
  CheckpointRun run;            // written into every checkpoint (runner state filled in)
  bool quiet = false;
  // A completed run's checkpoint is removed unless kept: it is only needed to continue an
  // unfinished run, and left next to the outputs it would be globbed with them (out/*.h5).
  bool keep_checkpoint = false;
};

// Runs to the end (or a signal) and prints the summary. Exit codes: 0 completed, 3 numerical
// failure or a checkpoint that could not be written, 128 + signal when interrupted.
int drive(Simulation& sim, RunOutput& output, Session& session, const RunnerState* resume);

}  // namespace swell::cli

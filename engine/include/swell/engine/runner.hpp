#pragma once
// Drives a Simulation to the end of its protocol: samples every output.interval (and at each
// phase end), writes them, reports progress, honours a stop request, and leaves a complete file
// whatever happens (completed, interrupted, failed).
#include <atomic>
#include <functional>
#include <string>

#include "swell/engine/observables.hpp"

namespace swell {

class Simulation;
class RunOutput;

struct Progress {
  Phase phase;
  Sample last;             // most recent sample
  double steps_per_second;
  double seconds_left;     // estimate, < 0 when unknown
  double wall_seconds;
};

// The runner's own state between two steps; a checkpoint saves it with the simulation's, so that
// a resumed run samples and checkpoints at the same steps as one that never stopped.
struct RunnerState {
  double next_sample = 0.0;      // time of the next regular sample (a multiple of output.interval)
  std::int64_t samples = 0;      // regular samples recorded so far (not the extra one at a signal)
  double next_checkpoint = 0.0;  // time of the next periodic checkpoint
  double wall_seconds = 0.0;     // wall time of the run so far, over every process that ran it
  double cpu_seconds = 0.0;      // processor time of the same (all threads; less than the wall
                                 // time when the run shared its core with others)
};

struct RunOptions {
  // Non-zero: finish the step, write a checkpoint (when checkpoints are on), record a sample,
  // close, return.
  const std::atomic<int>* stop_signal = nullptr;
  double progress_interval = 3.0;                 // wall seconds between progress reports
  std::function<void(const Progress&)> on_progress;
  std::function<void(const Sample&)> on_sample;  // every recorded sample, for embedding programs
  // Checkpoints: called after the first step at or after every multiple of checkpoint_interval
  // (simulated time; 0: never) and at a stop signal, with the state to save. Its exceptions stop
  // the run as "failed" (a run that cannot save its state should not go on for days).
  double checkpoint_interval = 0.0;
  std::function<void(const Simulation&, const RunnerState&)> on_checkpoint;
  // Continue a run from a checkpoint: no sample at the start, sampling and checkpoints go on
  // from this state.
  const RunnerState* resume = nullptr;
};

struct RunResult {
  std::string status;  // completed, interrupted, failed
  std::string message;
  int signal = 0;      // the stop signal, when interrupted
  bool checkpoint_failed = false;  // failed because a checkpoint could not be written
  Sample last;
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;
};

// Runs to completion. `output` may be null (no file). Numerical errors are caught and reported
// as status "failed" after the file is finished.
RunResult run(Simulation& sim, RunOutput* output, const RunOptions& options = {});
// wall_seconds and cpu_seconds of the result count RunOptions::resume's too.

// Estimated number of steps until the protocol ends (for progress reports).
double estimated_steps_left(const Simulation& sim);

}  // namespace swell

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

struct RunOptions {
  const std::atomic<int>* stop_signal = nullptr;  // non-zero: finish the sample, close, return
  double progress_interval = 3.0;                 // wall seconds between progress reports
  std::function<void(const Progress&)> on_progress;
  std::function<void(const Sample&)> on_sample;  // every recorded sample, for embedding programs
};

struct RunResult {
  std::string status;  // completed, interrupted, failed
  std::string message;
  int signal = 0;      // the stop signal, when interrupted
  Sample last;
  double wall_seconds = 0.0;
};

// Runs to completion. `output` may be null (no file). Numerical errors are caught and reported
// as status "failed" after the file is finished.
RunResult run(Simulation& sim, RunOutput* output, const RunOptions& options = {});

// Estimated number of steps until the protocol ends (for progress reports).
double estimated_steps_left(const Simulation& sim);

}  // namespace swell

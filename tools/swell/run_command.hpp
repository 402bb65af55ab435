#pragma once
#include <string>
#include <vector>

namespace swell {
extern const char* const kVersionString;
}

namespace swell::cli {

// --checkpoint-every not given: 1/20 of the protocol's duration (default_checkpoint_interval).
constexpr double kDefaultCheckpointEvery = -1.0;

struct RunArgs {
  std::string config, output, kernel = "simd";
  std::string checkpoint;  // checkpoint path; empty: OUT.checkpoint.h5
  double checkpoint_every = kDefaultCheckpointEvery;  // simulated time; 0: none
  bool keep_checkpoint = false;                       // keep it when the run completes
  std::vector<std::string> overrides;
  int threads = 0;
  bool quiet = false, force = false;
};

// Exit codes: 0 completed, 2 bad input (nothing written), 3 numerical failure (file valid),
// 128 + signal when interrupted (file valid).
int run_command(const RunArgs& args);

struct ResumeArgs {
  std::string checkpoint, output;  // output empty: continue in the run's own file
  double checkpoint_every = kDefaultCheckpointEvery;  // not given: the run's interval
  bool keep_checkpoint = false;
  int threads = 0;
  bool quiet = false, force = false;
};

// Exit codes as run_command; 2 also for an unusable checkpoint or output file (nothing changed).
int resume_command(const ResumeArgs& args);

}  // namespace swell::cli

#pragma once
#include <string>
#include <vector>

namespace swell::cli {

struct SweepArgs {
  std::vector<std::string> sweeps;  // sweep files, whose cases run in one pool
  std::string output_dir;           // one sweep: its directory; several: each in DIR/STEM (default out)
  std::vector<std::string> overrides;  // applied to every case, after the sweep's own
  int jobs = 0;                        // parallel cases; 0: balanced_jobs (sweep_jobs.hpp)
  bool force = false, quiet = false;
  std::string kernel = "simd";
};

// One case of a sweep: its name, its --set overrides, the config it resolves to (to_toml, the
// identity of the run) and its estimated peak memory.
struct SweepCase {
  std::string name;
  std::vector<std::string> overrides;
  std::string config_text;
  double estimated_bytes = 0;
};

struct SweepPlan {
  std::string base_config;  // absolute path
  std::string parameter;    // the swept key
  std::vector<SweepCase> cases;
};

// Reads a sweep file (docs in examples/sweep_friction.toml); `extra` overrides are added to every
// case after its own, and every case is validated as the run it will be. Throws ConfigError.
SweepPlan read_sweep(const std::string& path, const std::vector<std::string>& extra = {});

// Runs the cases of every sweep file `jobs` at a time. A case whose config and kernel are those
// of another case (in any of the files) is run once and its output copied. Exit codes: 0 every
// case completed, 2 bad input, 3 a case failed, 128 + signal interrupted.
int sweep_command(const SweepArgs& args);

}  // namespace swell::cli

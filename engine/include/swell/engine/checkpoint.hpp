#pragma once
// Checkpoints: the complete state of a run in one HDF5 file (layout: docs/output.md), written
// so that the file on disk is always a complete checkpoint, and read back with every value
// validated, so that a damaged or foreign file is refused instead of continued wrongly.
#include <stdexcept>
#include <string>
#include <vector>

#include "swell/engine/config.hpp"
#include "swell/engine/runner.hpp"
#include "swell/engine/simulation.hpp"

namespace swell {

// A checkpoint that cannot be used: unreadable, damaged, from another version, not a swell
// checkpoint, or inconsistent. The message names the file and the problem, on one line.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a checkpoint holds besides the simulation state: how to rebuild the Config and where the
// run's time series goes.
struct CheckpointRun {
  std::string config_source;           // the config file text as given
  std::string config_file;             // its path (for messages and the output's attributes)
  std::vector<std::string> overrides;  // --set arguments
  std::string kernel;                  // kernel_name() of the run's kernel
  double checkpoint_interval = 0.0;    // simulated time between checkpoints
  std::string output_path;             // the HDF5 file the series is written to
  std::string output_run_id;           // its run_id attribute
  std::int64_t output_first_sample = 0;  // index in the run's series of that file's first row
  RunnerState runner;
};

struct Checkpoint {
  std::string version;  // program version that wrote it (equal to kVersion once read)
  std::string created;  // UTC time it was written
  CheckpointRun run;
  Config config;        // parsed from run.config_source and run.overrides
  KernelKind kernel = KernelKind::Simd;
  SimulationState state;
};

// Writes `path` atomically: into `path`.tmp in the same directory, closed, fsync'ed, then
// renamed over `path` (and the directory fsync'ed), so a crash leaves the previous checkpoint
// or the new one, never a partial file. Throws h5::Hdf5Error or std::system_error.
void write_checkpoint(const std::string& path, const Simulation& sim, const CheckpointRun& run);

// Reads and validates a checkpoint: format, version, config, sizes, finite values, ids a
// permutation, pair indices in range, keys sorted and matching the ids. Throws CheckpointError
// and nothing else for any content of the file (the entry point for a fuzz target).
Checkpoint read_checkpoint(const std::string& path);

// A Simulation that continues the checkpoint's run bitwise.
Simulation restore_simulation(const Checkpoint& checkpoint);

// The default --checkpoint-every: 1/20 of the protocol's simulated duration (mixing, growth
// from nu0 to nu_max, relaxation), so a crash loses at most 5% of a run of any length.
double default_checkpoint_interval(const Config& config);

// The default checkpoint path of an output file: OUT.h5 -> OUT.checkpoint.h5.
std::string default_checkpoint_path(const std::string& output_path);

}  // namespace swell

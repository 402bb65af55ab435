#pragma once
// The HDF5 file of one run (layout: docs/output.md). Created before the first step with the
// configuration and every parameter; one row per sample appended to each /series dataset and
// flushed, so the file is readable however the run ends; /final and /summary written at the end.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "swell/engine/config.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/observables.hpp"

namespace swell {

class Simulation;

struct RunMetadata {
  std::string config_source;           // the config file text as given
  std::string config_name;             // its path
  std::vector<std::string> overrides;  // --set arguments
  std::string kernel = "reference";
  int threads = 1;
};

extern const char* const kVersion;  // program version written to every file

// Names, units and descriptions of the /series datasets, in file order.
struct SeriesInfo {
  std::string name, unit, description;
};
const std::vector<SeriesInfo>& series_layout();

class RunOutput {
 public:
  RunOutput(const std::string& path, const Config& config, const RunMetadata& meta);
  ~RunOutput();
  RunOutput(const RunOutput&) = delete;
  RunOutput& operator=(const RunOutput&) = delete;

  // Continues the file a checkpointed run wrote: keeps the first `rows` rows of every series
  // (the later ones were written after the checkpoint and will be written again), removes
  // /final and sets the status back to "running". Throws h5::Hdf5Error.
  static std::unique_ptr<RunOutput> reopen(const std::string& path, std::size_t rows);

  // A file started by `swell resume -o`: records the checkpoint it continues and the index of
  // its first row in the run's series (the rows before it are in the file the run wrote first).
  void mark_resumed(const std::string& checkpoint, std::int64_t first_sample);

  void append(const Sample& sample);
  // status: "completed", "interrupted" or "failed"; writes /final and /summary and closes.
  void finish(const Simulation& sim, const Sample& last, const std::string& status, const std::string& message,
              double wall_seconds, double cpu_seconds);
  std::size_t samples() const { return samples_; }
  // A random identifier written when the file is created, so that a checkpoint can tell its
  // run's file from another file at the same path.
  const std::string& run_id() const { return run_id_; }

 private:
  RunOutput();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t samples_ = 0;
  std::string run_id_;
};

}  // namespace swell

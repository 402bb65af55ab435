#pragma once
// The HDF5 file of one run (layout: docs/output.md). Created before the first step with the
// configuration and every parameter; one row per sample appended to each /series dataset and
// flushed, so the file is readable however the run ends; /final and /summary written at the end.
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

  void append(const Sample& sample);
  // status: "completed", "interrupted" or "failed"; writes /final and /summary and closes.
  void finish(const Simulation& sim, const Sample& last, const std::string& status, const std::string& message,
              double wall_seconds);
  std::size_t samples() const { return samples_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t samples_ = 0;
};

}  // namespace swell

#include "swell/engine/memory_estimate.hpp"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace swell {
namespace {

// Measured (docs/benchmarks.md, "Large systems"; build/bench/bench_memory dense.h5 COPIES): the
// peak resident set of 20 steps of the nu = 0.64 packing and one more rebuild of the lists is
// 3138 MiB at N = 1.728e6, 1904 bytes per particle (the sixth session's two lists and spare
// merge tables; 1402 bytes with one list); the process itself is about 13 MiB. The
// margin of 1.5 covers the ~15% more candidate pairs at nu = 0.75, allocator slack and the
// output's buffers; the fixed part covers thread stacks and the HDF5 and OpenMP runtimes.
constexpr double kProcessBytes = 64.0 * 1024 * 1024;
constexpr double kBytesPerParticle = 1.5 * 1904;

std::optional<double> meminfo_available() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kib = 0;
  std::string unit;
  while (in >> key >> kib) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kib * 1024.0;
  }
  return std::nullopt;
}

// cgroup v2: memory.max minus memory.current of this process's group, if limited.
std::optional<double> cgroup_remaining() {
  std::ifstream self("/proc/self/cgroup");
  std::string line, path;
  while (std::getline(self, line))
    if (line.rfind("0::", 0) == 0) path = line.substr(3);
  if (path.empty()) return std::nullopt;
  const std::string dir = "/sys/fs/cgroup" + path;
  std::ifstream max_in(dir + "/memory.max"), cur_in(dir + "/memory.current");
  std::string max_text;
  double current = 0;
  if (!(max_in >> max_text) || max_text == "max" || !(cur_in >> current)) return std::nullopt;
  const double max = std::strtod(max_text.c_str(), nullptr);
  return max > current ? max - current : 0.0;
}

}  // namespace

double estimated_run_bytes(const Config& config) {
  return kProcessBytes + kBytesPerParticle * static_cast<double>(config.particle_count());
}

double parse_byte_size(const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string suffix = text.substr(used);
  double scale = 1;
  if (suffix.size() == 1) {
    const char s = static_cast<char>(std::toupper(static_cast<unsigned char>(suffix[0])));
    const std::string units = "KMGT";
    const auto k = units.find(s);
    if (k != std::string::npos) {
      scale = std::pow(1024.0, static_cast<double>(k + 1));
      suffix.clear();
    }
  }
  if (used == 0 || !suffix.empty() || !std::isfinite(v) || v < 0)
    throw ConfigError(fmt::format("SWELL_MEMORY_LIMIT = '{}': expected a number of bytes, optionally with K, M, G or T", text));
  return v * scale;
}

std::optional<MemoryLimit> available_memory() {
  if (const char* env = std::getenv("SWELL_MEMORY_LIMIT"))
    return MemoryLimit{parse_byte_size(env), "SWELL_MEMORY_LIMIT"};
  auto avail = meminfo_available();
  if (!avail) return std::nullopt;
  MemoryLimit limit{*avail, "available (MemAvailable)"};
  if (auto cg = cgroup_remaining(); cg && *cg < limit.bytes) limit = {*cg, "left in this cgroup (memory.max)"};
  return limit;
}

std::string format_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int k = 0;
  while (bytes >= 1024.0 && k < 5) bytes /= 1024.0, ++k;
  return fmt::format("{:.3g} {}", bytes, units[k]);
}

void check_memory(double needed, const MemoryLimit& limit, const std::string& what) {
  if (needed <= limit.bytes) return;
  throw ConfigError(fmt::format(
      "{} needs about {} of memory, more than the {} {}: use fewer particles (system.n_per_side), "
      "or set SWELL_MEMORY_LIMIT=BYTES if the estimate is wrong",
      what, format_bytes(needed), format_bytes(limit.bytes), limit.source));
}

void check_memory(const Config& config) {
  const auto limit = available_memory();
  if (!limit) return;
  check_memory(estimated_run_bytes(config), *limit,
               fmt::format("config: system.n_per_side = {} (N = {:.4g} particles)", config.system.n_per_side,
                           static_cast<double>(config.particle_count())));
}

}  // namespace swell

#pragma once
// Will a run fit in memory? The estimate comes from measured peak resident sets (docs/benchmarks.md,
// "Large systems"), not from counting arrays, so it includes the allocator, the pair-list rebuild's
// temporaries and the libraries. `swell run` and `swell sweep` refuse a config that does not fit
// before they allocate anything.
#include <cstdint>
#include <optional>
#include <string>

#include "swell/engine/config.hpp"

namespace swell {

// Peak resident bytes of one run of `config` (a safe upper estimate for nu up to 0.75).
double estimated_run_bytes(const Config& config);

struct MemoryLimit {
  double bytes;
  std::string source;  // where the figure comes from, for the message
};
// SWELL_MEMORY_LIMIT (bytes, or with a suffix K, M, G, T: powers of 1024) when set; otherwise
// MemAvailable of /proc/meminfo, lowered to the cgroup's remaining memory.max when there is one.
// Nothing when neither can be read (the check is then skipped). Throws ConfigError for a
// malformed SWELL_MEMORY_LIMIT.
std::optional<MemoryLimit> available_memory();
double parse_byte_size(const std::string& text);  // "512M" -> 536870912; throws ConfigError

std::string format_bytes(double bytes);  // "1.5 GiB"

// Throws ConfigError (one line) when `bytes_needed` exceeds the limit. `what` names the run(s).
void check_memory(double bytes_needed, const MemoryLimit& limit, const std::string& what);
// The same for one run of `config` against available_memory().
void check_memory(const Config& config);

}  // namespace swell

#pragma once
// How many cases `swell sweep` runs at once when -j is not given.
#include <cstddef>

namespace swell::cli {

// Cases run `jobs` at a time and the system shares the cores among them. For cases of equal
// length, every round of `jobs` cases keeps all `cores` busy; the last round, of
// cases % jobs, leaves cores idle for a whole case when it holds more than none and fewer
// than `cores`. So the smallest jobs >= cores without such a round is taken: 11 cases on 2
// cores run 3 at a time (rounds of 3, 3, 3 and 2 cases), not 2 at a time (a last round of one
// case, on one core, while the other waits). Fewer cases than cores: one each. Sharing a core
// costs a run about 1.5% more processor time; a waiting core costs the 11 cases' pool about 8%
// of its wall time (docs/benchmarks.md, "Twenty-third session").
inline int balanced_jobs(std::size_t cases, int cores) {
  if (cores < 1) cores = 1;
  if (cases <= static_cast<std::size_t>(cores)) return cases ? static_cast<int>(cases) : 1;
  std::size_t jobs = static_cast<std::size_t>(cores);
  while (cases % jobs != 0 && cases % jobs < static_cast<std::size_t>(cores)) ++jobs;
  return static_cast<int>(jobs);
}

}  // namespace swell::cli

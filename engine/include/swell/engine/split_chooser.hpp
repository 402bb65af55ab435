#pragma once
// Chooses between a step on one thread and the owner split of two (Simulation::set_threads),
// which give the same bits, by the time a step took in each. Which is faster depends on the
// machine of the moment: on this project's shared two-vCPU machine a cache line went from one
// core to the other and back in 152-180 ns in one hour and in 575-740 ns in another, and the
// split's dense step went from 0.7 to 1.8 times the one-thread step with it (docs/benchmarks.md,
// "Thirty-first session"); the rate-0.2 run forced to split took 1.6 times as long as with the
// split never taken, then, minutes later, 10.5 s, as long as that. So each mode's cost is
// measured where the run is, the faster kept, and the other tried again now and then: after
// `kFirstRetry` intervals, twice as many after each retry that lost, up to `kLongestRetry`.
#include <algorithm>
#include <cstdint>

namespace swell {

class SplitChooser {
 public:
  static constexpr int kFirstRetry = 4, kLongestRetry = 64;
  static constexpr std::uint64_t kFewestSteps = 4;  // an interval shorter than this measures nothing
  // Steps at the start of an interval that its measurement leaves out: the first takes the
  // rebuild, and the first steps after a change of mode move the particles' rows between the
  // cores (a first split measured at 2.3 times the one-thread step, and then at 0.8 times).
  static constexpr int kSettlingSteps = 2;

  // The steps of the interval that ends now, in the mode chosen for it, and their cycles.
  void note(bool owner, std::uint64_t steps, std::uint64_t cycles) {
    if (steps >= kFewestSteps) per_step_[owner ? 1 : 0] = static_cast<double>(cycles) / static_cast<double>(steps);
  }
  // The mode of the next interval: true for the owner split.
  bool choose() {
    if (per_step_[1] == 0.0) return true;  // never measured: each mode once, the split first
    if (per_step_[0] == 0.0) return false;
    const bool best = per_step_[1] <= per_step_[0];
    if (retrying_) {
      retrying_ = false;
      retry_after_ = best == retried_ ? kFirstRetry : std::min(2 * retry_after_, kLongestRetry);
    }
    if (++since_retry_ >= retry_after_) {
      since_retry_ = 0;
      retrying_ = true;
      retried_ = !best;
      return !best;
    }
    return best;
  }
  // The cycles per step last measured in each mode (0: not yet).
  double per_step(bool owner) const { return per_step_[owner ? 1 : 0]; }

 private:
  double per_step_[2] = {0.0, 0.0};  // one thread, the owner split
  int retry_after_ = kFirstRetry, since_retry_ = 0;
  bool retrying_ = false, retried_ = false;
};

}  // namespace swell

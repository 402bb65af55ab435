// SplitChooser: which of one thread and the owner split a run takes between two rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "swell/engine/split_chooser.hpp"

using swell::SplitChooser;

namespace {
// One interval in the mode the chooser picks, at `one` or `split` cycles a step.
bool interval(SplitChooser& c, double one, double split) {
  const bool owner = c.choose();
  c.note(owner, 100, static_cast<std::uint64_t>(100 * (owner ? split : one)));
  return owner;
}
}  // namespace

TEST(SplitChooser, MeasuresTheSplitThenOneThreadFirst) {
  SplitChooser c;
  EXPECT_TRUE(interval(c, 10.0, 20.0));
  EXPECT_FALSE(interval(c, 10.0, 20.0));
  EXPECT_EQ(c.per_step(true), 20.0);
  EXPECT_EQ(c.per_step(false), 10.0);
}

TEST(SplitChooser, KeepsTheFasterAndRetriesTheOtherLessOftenWhileItLoses) {
  SplitChooser c;
  interval(c, 10.0, 20.0), interval(c, 10.0, 20.0);
  // One thread is faster: the split is tried again in the 4th interval, then after 8, 16, 32, 64, 64.
  std::vector<int> retries;
  for (int k = 0; k < 300; ++k)
    if (interval(c, 10.0, 20.0)) retries.push_back(k);
  ASSERT_GE(retries.size(), 6u);
  EXPECT_EQ(retries[0], 3);
  for (std::size_t r = 1; r < retries.size(); ++r) {
    const int gap = retries[r] - retries[r - 1];
    EXPECT_EQ(gap, std::min(SplitChooser::kLongestRetry, SplitChooser::kFirstRetry << r)) << "retry " << r;
  }
}

TEST(SplitChooser, SwitchesWhenTheOtherModeBecomesFaster) {
  SplitChooser c;
  interval(c, 10.0, 20.0), interval(c, 10.0, 20.0);
  for (int k = 0; k < 20; ++k) interval(c, 10.0, 20.0);
  // The machine changes: the split now takes half of one thread's time. Within the longest
  // wait for a retry it is found, and then kept, except for retries of one thread.
  int first_split = -1, splits = 0;
  for (int k = 0; k < 200; ++k) {
    const bool owner = interval(c, 10.0, 5.0);
    if (owner && first_split < 0) first_split = k;
    if (k >= 100) splits += owner;
  }
  ASSERT_GE(first_split, 0);
  EXPECT_LE(first_split, SplitChooser::kLongestRetry);
  EXPECT_GE(splits, 95);
}

TEST(SplitChooser, AShortIntervalMeasuresNothing) {
  SplitChooser c;
  c.note(true, SplitChooser::kFewestSteps - 1, 1000);
  EXPECT_EQ(c.per_step(true), 0.0);
  EXPECT_TRUE(c.choose());  // still unmeasured: the split is tried first
}

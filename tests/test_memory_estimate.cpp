// The memory estimate and the refusal of runs that do not fit (engine/src/memory_estimate.cpp):
// the estimate stays above the peak resident set measured for the large system, the limit comes
// from SWELL_MEMORY_LIMIT or the machine, and the refusal names the need and the limit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "swell/engine/config.hpp"
#include "swell/engine/memory_estimate.hpp"

namespace {

using swell::ConfigError;
using ::testing::HasSubstr;

swell::Config with_n(std::int64_t n) {
  swell::Config c;
  c.system.n_per_side = n;
  return c;
}

// Restores SWELL_MEMORY_LIMIT when a test ends.
struct LimitEnv {
  std::string saved;
  bool had;
  LimitEnv() : had(std::getenv("SWELL_MEMORY_LIMIT") != nullptr) {
    if (had) saved = std::getenv("SWELL_MEMORY_LIMIT");
  }
  ~LimitEnv() {
    if (had) setenv("SWELL_MEMORY_LIMIT", saved.c_str(), 1);
    else unsetenv("SWELL_MEMORY_LIMIT");
  }
};

TEST(MemoryEstimate, ParsesByteSizes) {
  EXPECT_EQ(swell::parse_byte_size("1000"), 1000.0);
  EXPECT_EQ(swell::parse_byte_size("2K"), 2048.0);
  EXPECT_EQ(swell::parse_byte_size("1.5g"), 1.5 * 1024 * 1024 * 1024);
  EXPECT_EQ(swell::parse_byte_size("3T"), 3.0 * 1024 * 1024 * 1024 * 1024);
  for (const char* bad : {"", "lots", "-1", "5X", "1MB", "nan", "inf"})
    EXPECT_THROW(swell::parse_byte_size(bad), ConfigError) << bad;
}

// The figures measured by bench_memory (docs/benchmarks.md, "Large systems"): peak RSS of the
// nu = 0.64 packing tiled to N = 1.728e6. The estimate must not be below what was measured.
TEST(MemoryEstimate, IsAboveTheMeasuredPeakAndLinearInN) {
  constexpr double kMeasuredPeakAt1728000 = 3138.0 * 1024 * 1024;
  EXPECT_GT(swell::estimated_run_bytes(with_n(120)), kMeasuredPeakAt1728000);
  // ... but not so far above that it refuses what the machine can run: N = 1e6 fits in 8 GiB.
  EXPECT_LT(swell::estimated_run_bytes(with_n(100)), 8.0 * 1024 * 1024 * 1024);
  const double a = swell::estimated_run_bytes(with_n(10)), b = swell::estimated_run_bytes(with_n(20)),
               c = swell::estimated_run_bytes(with_n(30));
  EXPECT_NEAR((c - b) / (30.0 * 30 * 30 - 20.0 * 20 * 20), (b - a) / (20.0 * 20 * 20 - 10.0 * 10 * 10), 1e-6);
}

TEST(MemoryEstimate, FakeLimitRefusesWhatDoesNotFit) {
  const swell::MemoryLimit limit{2.0 * 1024 * 1024 * 1024, "test limit"};
  const double small = swell::estimated_run_bytes(with_n(20));
  const double large = swell::estimated_run_bytes(with_n(200));
  EXPECT_NO_THROW(swell::check_memory(small, limit, "small"));
  try {
    swell::check_memory(large, limit, "config: large");
    FAIL() << "no error for " << large << " bytes against 2 GiB";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("config: large needs about"));
    EXPECT_THAT(e.what(), HasSubstr("more than the 2 GiB test limit"));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

TEST(MemoryEstimate, EnvironmentOverridesTheMachine) {
  LimitEnv restore;
  setenv("SWELL_MEMORY_LIMIT", "3G", 1);
  auto limit = swell::available_memory();
  ASSERT_TRUE(limit);
  EXPECT_EQ(limit->bytes, 3.0 * 1024 * 1024 * 1024);
  EXPECT_EQ(limit->source, "SWELL_MEMORY_LIMIT");
  EXPECT_NO_THROW(swell::check_memory(with_n(50)));
  EXPECT_THROW(swell::check_memory(with_n(200)), ConfigError);
  setenv("SWELL_MEMORY_LIMIT", "12 parsecs", 1);
  EXPECT_THROW(swell::available_memory(), ConfigError);
  unsetenv("SWELL_MEMORY_LIMIT");
  limit = swell::available_memory();
  ASSERT_TRUE(limit) << "no /proc/meminfo";
  EXPECT_GT(limit->bytes, 0.0);
  EXPECT_NO_THROW(swell::check_memory(with_n(12)));  // the default case fits any machine that runs the tests
}

}  // namespace

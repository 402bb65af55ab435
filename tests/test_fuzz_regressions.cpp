// Replays the fuzzers' saved inputs through their entry points in the normal build (g++, no
// libFuzzer): every input that once crashed a target stays a test (tests/fuzz/regressions/), and
// the seed corpus must pass too. A crash or sanitizer report ends the program (a failure); a
// wrong outcome is reported per file with the entry point's description.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "checkpoint_input.hpp"
#include "config_input.hpp"

namespace fs = std::filesystem;

namespace {

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs `problem` on every file of the given directories; returns how many files were replayed.
template <class Problem>
int replay(const std::vector<std::string>& dirs, Problem problem) {
  int count = 0;
  for (const auto& d : dirs) {
    const fs::path dir = fs::path(SWELL_SOURCE_DIR) / "tests/fuzz" / d;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (!entry.is_regular_file() || entry.path().filename() == "README.md") continue;
      const auto data = bytes_of(entry.path());
      EXPECT_EQ(problem(data.data(), data.size()), "") << entry.path();
      ++count;
    }
  }
  return count;
}

TEST(FuzzRegressions, ConfigInputsAreHandled) {
  const int n = replay({"corpus/config", "regressions/config"}, swell::fuzz::config_input_problem);
  EXPECT_GE(n, 5) << "the seed corpus tests/fuzz/corpus/config is missing";
}

TEST(FuzzRegressions, CheckpointInputsAreHandled) {
  const int n = replay({"corpus/checkpoint", "regressions/checkpoint"}, swell::fuzz::checkpoint_input_problem);
  EXPECT_GE(n, 1) << "the seed corpus tests/fuzz/corpus/checkpoint is missing";
}

// The checkpoint entry point accepts a real checkpoint and refuses a damaged one without a
// finding; both outcomes are what the replay above relies on.
TEST(FuzzRegressions, CheckpointInputRefusesDamageQuietly) {
  const fs::path seed = fs::path(SWELL_SOURCE_DIR) / "tests/fuzz/corpus/checkpoint/tiny.checkpoint.h5";
  ASSERT_TRUE(fs::exists(seed));
  auto data = bytes_of(seed);
  EXPECT_EQ(swell::fuzz::checkpoint_input_problem(data.data(), data.size()), "");
  data.resize(data.size() / 2);
  EXPECT_EQ(swell::fuzz::checkpoint_input_problem(data.data(), data.size()), "");
  EXPECT_EQ(swell::fuzz::checkpoint_input_problem(nullptr, 0), "");
}

// The entry point itself must be able to fail: the split of the input bytes is what the
// regression files rely on.
TEST(FuzzRegressions, ConfigInputSplitsAtTheFirstNul) {
  const std::string s = std::string("[a]\n", 4) + '\0' + "x.y=1\n\nz.w=2";
  const auto in = swell::fuzz::split_config_input(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  EXPECT_EQ(in.toml, "[a]\n");
  EXPECT_EQ(in.overrides, (std::vector<std::string>{"x.y=1", "z.w=2"}));
}

}  // namespace

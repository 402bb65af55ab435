// The swell program as a user meets it: exit codes, messages, files never half-written or
// overwritten, interruption by signals, and `swell info`.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "swell/engine/hdf5_file.hpp"
#include "swell_process.hpp"

using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using swell::testing::Outcome;
using swell::testing::read_all;

fs::path scratch() { return swell::testing::scratch_dir("swell_cli"); }

Outcome run_swell(const std::vector<std::string>& args, const std::string& env = "") {
  return swell::testing::run_swell_in(scratch(), args, env);
}

std::string write_config(const std::string& name, const std::string& text) {
  const fs::path p = scratch() / name;
  std::ofstream(p) << text;
  return p.string();
}

const char* kTiny =
    "[system]\nn_per_side = 3\nbox_length = 0.00625\n[growth]\ntarget_volume_fraction = 0.07\n"
    "[output]\ninterval = 0.002\n";

}  // namespace

TEST(Cli, RunWritesFileAndPrintsSummary) {
  const std::string cfg = write_config("tiny.toml", kTiny);
  const std::string out = (scratch() / "tiny.h5").string();
  fs::remove(out);
  const Outcome r = run_swell({"run", cfg, "-o", out, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* key : {"status      completed", "nu          0.070000", "steps", "wall time", "cpu time", "Z*"})
    EXPECT_THAT(r.out, HasSubstr(key));
  EXPECT_TRUE(fs::exists(out));
  const Outcome info = run_swell({"info", out});
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_THAT(info.out, HasSubstr("normal.k1"));
  EXPECT_THAT(info.out, HasSubstr("status"));
  EXPECT_THAT(info.out, HasSubstr("completed"));
  EXPECT_THAT(info.out, HasSubstr("samples in /series"));
}

// --set takes one value per occurrence: the config after it is the positional, not a second override.
TEST(Cli, SetBeforeTheConfigFileTakesOneValue) {
  const std::string cfg = write_config("tiny_set.toml", kTiny);
  const std::string out = (scratch() / "tiny_set.h5").string();
  fs::remove(out);
  const Outcome r = run_swell({"run", "--set", "growth.target_volume_fraction=0.065", cfg, "-o", out, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("nu          0.065000"));
}

TEST(Cli, ExistingOutputIsNeverOverwrittenWithoutForce) {
  const std::string cfg = write_config("tiny.toml", kTiny);
  const std::string out = (scratch() / "keep.h5").string();
  std::ofstream(out) << "precious";
  const Outcome r = run_swell({"run", cfg, "-o", out, "--quiet"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("exists"));
  EXPECT_THAT(r.err, HasSubstr("--force"));
  EXPECT_EQ(read_all(out), "precious");
  const Outcome forced = run_swell({"run", cfg, "-o", out, "--quiet", "--force"});
  EXPECT_EQ(forced.code, 0) << forced.err;
  EXPECT_NE(read_all(out), "precious");
}

TEST(Cli, RefusedRunWritesNoFile) {
  const std::string cfg = write_config("bad.toml", std::string(kTiny) + "[normal]\nk1 = 500.0\n");
  const std::string out = (scratch() / "refused.h5").string();
  fs::remove(out);
  const Outcome r = run_swell({"run", cfg, "-o", out, "--quiet"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("normal.k1 = 500"));
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, UnknownKeyAndBadSetAreRejectedByName) {
  const std::string cfg = write_config("tiny.toml", kTiny);
  const std::string out = (scratch() / "never.h5").string();
  fs::remove(out);
  Outcome r = run_swell({"run", cfg, "-o", out, "--set", "normal.stiffness=3"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown key 'normal.stiffness'"));
  r = run_swell({"run", cfg, "-o", out, "--set", "growth.rate=-1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("growth.rate = -1 is out of range: must be > 0"));
  r = run_swell({"run", cfg, "-o", out, "--set", "nonsense"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected section.key=value"));
  EXPECT_FALSE(fs::exists(out));
}

// A config too large for the machine is refused in one line before anything is allocated (the
// estimate is engine/src/memory_estimate.cpp). N = 1e9 needs terabytes; no machine running this
// test has them, and the refusal must come fast (no allocation, no file).
TEST(Cli, ConfigNeedingMoreMemoryThanAvailableIsRefused) {
  const std::string cfg = write_config("tiny.toml", kTiny);
  const std::string out = (scratch() / "huge.h5").string();
  fs::remove(out);
  const auto start = std::chrono::steady_clock::now();
  Outcome r = run_swell({"run", cfg, "-o", out, "--set", "system.n_per_side=1000", "--set", "system.box_length=2.5"});
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("swell: config: system.n_per_side = 1000 (N = 1e+09 particles) needs about"));
  EXPECT_THAT(r.err, HasSubstr("TiB of memory, more than the"));
  EXPECT_THAT(r.err, HasSubstr("available (MemAvailable)"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // n_per_side = 2000 (N = 8e9) is beyond what 32-bit particle ids can number: the range check
  // refuses it, also with exit code 2, before the memory check is reached.
  r = run_swell({"run", cfg, "-o", out, "--set", "system.n_per_side=2000", "--set", "system.box_length=5"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("system.n_per_side = 2000 is out of range"));
  EXPECT_FALSE(fs::exists(out));
}

// SWELL_MEMORY_LIMIT replaces the machine's figure: a limit below the process's own size refuses
// even the smallest run; a generous one lets it through.
TEST(Cli, MemoryLimitOverrideIsHonoured) {
  const std::string cfg = write_config("tiny.toml", kTiny);
  const std::string out = (scratch() / "limited.h5").string();
  fs::remove(out);
  Outcome r = run_swell({"run", cfg, "-o", out, "--quiet"}, "SWELL_MEMORY_LIMIT=1M ");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("more than the 1 MiB SWELL_MEMORY_LIMIT"));
  EXPECT_FALSE(fs::exists(out));
  r = run_swell({"run", cfg, "-o", out, "--quiet"}, "SWELL_MEMORY_LIMIT=lots ");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("SWELL_MEMORY_LIMIT = 'lots': expected a number of bytes"));
  r = run_swell({"run", cfg, "-o", out, "--quiet"}, "SWELL_MEMORY_LIMIT=64G ");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(Cli, MissingConfigFileIsReported) {
  const Outcome r = run_swell({"run", "/nonexistent/dir/case.toml", "-o", (scratch() / "x.h5").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("cannot read config file '/nonexistent/dir/case.toml'"));
}

TEST(Cli, InfoRejectsNonSwellFiles) {
  const std::string junk = write_config("junk.h5", "not hdf5 at all");
  Outcome r = run_swell({"info", junk});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("is not a readable HDF5 file"));
  r = run_swell({"info", (scratch() / "missing.h5").string()});
  EXPECT_EQ(r.code, 2);
}

// SIGINT and SIGTERM finish the current sample, close the file and exit with 128 + signal.
class CliSignal : public ::testing::TestWithParam<int> {};

TEST_P(CliSignal, InterruptedRunLeavesAReadableFile) {
  const int sig = GetParam();
  // A long case: growth to 0.5 takes minutes; we stop it after a few samples.
  const std::string cfg = write_config(
      "long.toml", "[system]\nn_per_side = 4\nbox_length = 0.008333333333333333\n[growth]\n"
                   "target_volume_fraction = 0.5\n[output]\ninterval = 0.001\n");
  const std::string out = (scratch() / ("signal" + std::to_string(sig) + ".h5")).string();
  fs::remove(out);
  const pid_t pid = swell::testing::spawn_swell({"run", cfg, "-o", out, "--quiet"}, "/dev/null", "");
  ASSERT_GT(pid, 0);
  // after some samples are on disk
  EXPECT_EQ(swell::testing::exit_code_after_signal(pid, sig, std::chrono::milliseconds(1500)), 128 + sig);
  swell::h5::Handle file = swell::h5::open_file(out);
  swell::h5::Handle summary = swell::h5::open_group(file.get(), "summary");
  EXPECT_EQ(swell::h5::read_attribute_string(summary.get(), "status"), "interrupted");
  const auto time = swell::h5::read_dataset_double(file.get(), "series/time");
  EXPECT_GT(time.size(), 1u);
  swell::h5::Handle final_group = swell::h5::open_group(file.get(), "final");
  EXPECT_EQ(swell::h5::read_attribute_double(final_group.get(), "time"), time.back());
}

INSTANTIATE_TEST_SUITE_P(Signals, CliSignal, ::testing::Values(SIGINT, SIGTERM));

TEST(Cli, ConfigKeyDocumentationMatchesTheProgram) {
  const Outcome r = run_swell({"keys"});
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(r.out, read_all(fs::path(SWELL_SOURCE_DIR) / "docs" / "config.md"))
      << "docs/config.md is stale: regenerate it with `swell keys > docs/config.md`";
}

// `swell run --checkpoint-every` and `swell resume` as a user meets them: a resumed run equals
// the uninterrupted one bitwise (in the same file or a new one), a run killed with SIGKILL at a
// random moment leaves a readable output and resumes to the same final state, SIGINT/SIGTERM
// write a final checkpoint, and damaged files give one line and exit code 2.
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
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "h5_compare.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell_process.hpp"

using ::testing::HasSubstr;
using ::testing::StartsWith;
namespace fs = std::filesystem;

namespace {

using swell::testing::Outcome;
using swell::testing::read_all;

fs::path scratch() { return swell::testing::scratch_dir("swell_resume"); }

std::string fresh(const std::string& name) {
  const fs::path p = scratch() / name;
  fs::remove(p);
  return p.string();
}

Outcome run_swell(const std::vector<std::string>& args) { return swell::testing::run_swell_in(scratch(), args); }

pid_t spawn_swell(const std::vector<std::string>& args) { return swell::testing::spawn_swell(args); }

std::string config_file() {
  const fs::path p = scratch() / "case.toml";
  std::ofstream(p) << "# the restart tests' case: see the --set arguments\n";
  return p.string();
}

// N = 64 grown to nu = 0.65 and relaxed: adhesive, sliding and rolling contacts. `rate` sets
// the length: 20 takes ~0.3 s, 0.75 a few seconds.
std::vector<std::string> run_args(const std::string& out, const std::string& rate, const std::string& every) {
  return {"run", config_file(), "-o", out, "--quiet", "--threads", "1", "--checkpoint-every", every, "--keep-checkpoint",
          "--set", "system.n_per_side=4", "--set", "system.box_length=0.008333333333333333",
          "--set", "growth.rate=" + rate, "--set", "growth.target_volume_fraction=0.65",
          "--set", "disorder.speed=0.3", "--set", "output.interval=0.0005", "--set", "relaxation.duration=0.02"};
}

std::string checkpoint_of(const std::string& out) { return out.substr(0, out.size() - 3) + ".checkpoint.h5"; }

// Runs swell to completion and returns how long it took: the runs below stop a second run of
// the same case at a moment chosen as a fraction of this, so that the stop falls inside that
// run however fast the build and the machine are (a fixed delay outlasted the run once the
// kernels got faster).
std::chrono::milliseconds timed_run(const std::vector<std::string>& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome r = run_swell(args);
  EXPECT_EQ(r.code, 0) << r.err;
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0);
}

// Waits for the process; returns its exit code, or 128 + signal.
int wait_for(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

TEST(Resume, CompletedRunRemovesItsCheckpointUnlessKept) {
  const std::string out = fresh("removed.h5");
  std::vector<std::string> args = run_args(out, "20", "0.004");
  args.erase(std::find(args.begin(), args.end(), "--keep-checkpoint"));
  ASSERT_EQ(run_swell(args).code, 0);
  EXPECT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(checkpoint_of(out)));
  EXPECT_FALSE(fs::exists(checkpoint_of(out) + ".tmp"));
}

TEST(Resume, ContinuesInTheSameFileOrANewOneBitwise) {
  const std::string whole = fresh("whole.h5"), part = fresh("part.h5"), tail = fresh("tail.h5");
  ASSERT_EQ(run_swell(run_args(whole, "20", "0")).code, 0);
  EXPECT_FALSE(fs::exists(checkpoint_of(whole))) << "--checkpoint-every 0 writes none";
  const Outcome first = run_swell(run_args(part, "20", "0.004"));
  ASSERT_EQ(first.code, 0) << first.err;
  // The run completed; its last checkpoint is from the relaxation. Continue from it into a new
  // file (the series from the checkpoint on) and, with --force, into the run's own file.
  const std::string checkpoint = checkpoint_of(part);
  ASSERT_TRUE(fs::exists(checkpoint));
  Outcome r = run_swell({"resume", checkpoint, "--quiet"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("holds a completed run: pass --force"));
  r = run_swell({"resume", checkpoint, "-o", tail, "--quiet", "--keep-checkpoint"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::int64_t first_sample = 0;
  {
    swell::h5::Handle f = swell::h5::open_file(tail);
    first_sample = swell::h5::read_attribute_int(f.get(), "first_sample");
    EXPECT_EQ(swell::h5::read_attribute_string(f.get(), "resumed_from"), fs::absolute(checkpoint).string());
  }
  EXPECT_GT(first_sample, 10);
  swell_test::expect_same_run(whole, tail, static_cast<std::size_t>(first_sample));
  r = run_swell({"resume", checkpoint, "--quiet", "--force", "--keep-checkpoint"});
  ASSERT_EQ(r.code, 0) << r.err;
  swell_test::expect_same_run(whole, part);
  r = run_swell({"resume", checkpoint, "-o", tail, "--quiet"});
  EXPECT_EQ(r.code, 2) << "an existing -o file needs --force";
  EXPECT_THAT(r.err, HasSubstr("exists"));
}

// SIGKILL at a random moment after the first checkpoint: the output file is readable, and
// resuming gives the final state of a run that was never killed.
TEST(Resume, KilledRunResumesToTheSameFinalState) {
  const std::string whole = fresh("whole_kill.h5"), killed = fresh("killed.h5");
  const auto duration = timed_run(run_args(whole, "0.75", "0.01"));
  ASSERT_FALSE(HasFailure());
  const pid_t pid = spawn_swell(run_args(killed, "0.75", "0.01"));
  ASSERT_GT(pid, 0);
  const std::string checkpoint = checkpoint_of(killed);
  for (int k = 0; k < 2000 && !fs::exists(checkpoint); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_TRUE(fs::exists(checkpoint)) << "no checkpoint within 4 s";
  // The first checkpoint comes after 1% of the simulated time; the kill within the first half
  // of the uninterrupted run's wall time leaves room for the machine to be twice as slow now.
  const unsigned seed = std::random_device{}();
  const int delay_ms = static_cast<int>(std::mt19937(seed)() % static_cast<unsigned>(std::max<std::int64_t>(1, duration.count() / 2)));
  std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
  ASSERT_EQ(waitpid(pid, nullptr, WNOHANG), 0) << "the run ended before the kill (delay " << delay_ms << " ms)";
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  ASSERT_EQ(wait_for(pid), 128 + SIGKILL);
  SCOPED_TRACE("killed after " + std::to_string(delay_ms) + " ms (seed " + std::to_string(seed) + ")");
  {
    // The killed run's file opens and its series read; it says it was cut off.
    swell::h5::Handle f = swell::h5::open_file(killed);
    const auto time = swell::h5::read_dataset_double(f.get(), "series/time");
    EXPECT_GT(time.size(), 1u);
    swell::h5::Handle summary = swell::h5::open_group(f.get(), "summary");
    EXPECT_EQ(swell::h5::read_attribute_string(summary.get(), "status"), "running");
  }
  const Outcome info = run_swell({"info", checkpoint});
  ASSERT_EQ(info.code, 0) << info.err;
  const Outcome r = run_swell({"resume", checkpoint, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  swell_test::expect_same_run(whole, killed);
}

// SIGINT and SIGTERM: exit 128 + signal after writing a final checkpoint at the step where the
// run stopped; resuming from it completes the run as if it had not stopped.
class ResumeSignal : public ::testing::TestWithParam<int> {};

TEST_P(ResumeSignal, StopWritesAFinalCheckpoint) {
  const int sig = GetParam();
  const std::string whole = fresh("whole_signal.h5"), stopped = fresh("stopped" + std::to_string(sig) + ".h5");
  const auto duration = timed_run(run_args(whole, "0.75", "0"));
  ASSERT_FALSE(HasFailure());
  // No periodic checkpoint in reach (every 1e3 us): the only one is written at the signal.
  const pid_t pid = spawn_swell(run_args(stopped, "0.75", "1000"));
  ASSERT_GT(pid, 0);
  // A third of the uninterrupted run: well past the start-up (the handlers are installed before
  // the first step) and well before the end.
  std::this_thread::sleep_for(duration / 3);
  ASSERT_EQ(waitpid(pid, nullptr, WNOHANG), 0) << "the run ended before the signal";
  ASSERT_EQ(kill(pid, sig), 0);
  ASSERT_EQ(wait_for(pid), 128 + sig);
  const std::string checkpoint = checkpoint_of(stopped);
  ASSERT_TRUE(fs::exists(checkpoint)) << "no final checkpoint";
  {
    swell::h5::Handle f = swell::h5::open_file(stopped);
    swell::h5::Handle fin = swell::h5::open_group(f.get(), "final");
    swell::h5::Handle ck = swell::h5::open_file(checkpoint);
    swell::h5::Handle sim = swell::h5::open_group(ck.get(), "simulation");
    EXPECT_EQ(swell::h5::read_attribute_double(sim.get(), "time"), swell::h5::read_attribute_double(fin.get(), "time"))
        << "the checkpoint is the state the run stopped in";
  }
  const Outcome r = run_swell({"resume", checkpoint, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  swell_test::expect_same_run(whole, stopped);
}

INSTANTIATE_TEST_SUITE_P(Signals, ResumeSignal, ::testing::Values(SIGINT, SIGTERM));

// ---------------------------------------------------------------------------------------------
// Damaged and foreign files: `swell resume` and `swell info` print one line and exit with 2.

namespace {

// A valid checkpoint (mid-run) and the run's output, made once.
const std::string& good_checkpoint() {
  static const std::string path = [] {
    const std::string out = fresh("good.h5");
    const Outcome r = run_swell(run_args(out, "20", "0.004"));
    if (r.code != 0) ADD_FAILURE() << r.err;
    return checkpoint_of(out);
  }();
  return path;
}

void flip_byte_in_x(const std::string& path) {
  swell::h5::Handle f = swell::h5::open_file(path);
  swell::h5::Handle set(H5Dopen2(f.get(), "particles/x", H5P_DEFAULT), H5Dclose, "open x");
  hsize_t offset[1] = {0}, size = 0;
  haddr_t address = 0;
  unsigned mask = 0;
  ASSERT_GE(H5Dget_chunk_info_by_coord(set.get(), offset, &mask, &address, &size), 0);
  f.close();
  std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
  io.seekp(static_cast<std::streamoff>(address + 8 * 11 + 5));
  io.put('\x7f');
}

struct Damage {
  const char* name;
  void (*apply)(const std::string& path);
  const char* message;
};

const Damage kDamages[] = {
    {"Truncated", [](const std::string& p) { fs::resize_file(p, fs::file_size(p) * 2 / 3); }, "checkpoint"},
    {"CorruptedBytes", flip_byte_in_x, "damaged or truncated"},
    {"OtherVersion",
     [](const std::string& p) {
       swell::h5::Handle f = swell::h5::open_file_rw(p);
       swell::h5::write_attribute_fixed(f.get(), "version", "9.9.9");
     },
     "written by swell 9.9.9"},
    {"NotHdf5", [](const std::string& p) { std::ofstream(p, std::ios::trunc) << "[system]\nn_per_side = 3\n"; },
     "HDF5 file"},
    {"HdfNotSwell",
     [](const std::string& p) {
       swell::h5::Handle f = swell::h5::create_file(p);
       swell::h5::write_attribute(f.get(), "creator", std::string("someone else"));
     },
     "not a swell"},
    {"MissingDataset",
     [](const std::string& p) {
       swell::h5::Handle f = swell::h5::open_file_rw(p);
       H5Ldelete(f.get(), "pair_list/key", H5P_DEFAULT);
     },
     "dataset /pair_list/key is missing"},
    {"WrongSize",
     [](const std::string& p) {
       swell::h5::Handle f = swell::h5::open_file_rw(p);
       H5Ldelete(f.get(), "particles/wz", H5P_DEFAULT);
       swell::h5::Handle g = swell::h5::open_group(f.get(), "particles");
       swell::h5::write_dataset(g.get(), "wz", std::vector<double>(65, 0.0), 65);
     },
     "dataset /particles/wz has 65 rows, expected 64"},
};

}  // namespace

class ResumeBadFile : public ::testing::TestWithParam<Damage> {};

TEST_P(ResumeBadFile, OneLineAndExitCode2) {
  const Damage& d = GetParam();
  const std::string path = fresh(std::string("damaged_") + d.name + ".checkpoint.h5");
  fs::copy_file(good_checkpoint(), path);
  d.apply(path);
  for (const char* command : {"resume", "info"}) {
    const Outcome i = std::string(command) == "info" ? run_swell({"info", path})
                                                     : run_swell({"resume", path, "-o", fresh("never.h5"), "--quiet"});
    EXPECT_EQ(i.code, 2) << command;
    EXPECT_THAT(i.err, StartsWith("swell: ")) << command;
    EXPECT_THAT(i.err, HasSubstr(d.message)) << command;
    EXPECT_EQ(std::count(i.err.begin(), i.err.end(), '\n'), 1) << command << ": " << i.err;
    EXPECT_TRUE(i.out.empty()) << command;
  }
  EXPECT_FALSE(fs::exists(scratch() / "never.h5")) << "nothing written";
}

INSTANTIATE_TEST_SUITE_P(Damages, ResumeBadFile, ::testing::ValuesIn(kDamages),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(ResumeBadFile, OutputFileGivenAsCheckpoint) {
  const std::string out = fresh("an_output.h5");
  ASSERT_EQ(run_swell(run_args(out, "20", "0")).code, 0);
  const Outcome r = run_swell({"resume", out, "--quiet"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("a swell output file, not a checkpoint"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(ResumeBadFile, TruncatedOutputFileInInfo) {
  const std::string out = fresh("cut_output.h5");
  ASSERT_EQ(run_swell(run_args(out, "20", "0")).code, 0);
  fs::resize_file(out, fs::file_size(out) / 2);
  const Outcome r = run_swell({"info", out});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, StartsWith("swell: "));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// swell sweep: runs every case as its own process, skips complete cases on a rerun, reruns
// incomplete ones or ones whose config changed, runs a case shared by several sweeps once, and
// refuses a bad sweep before starting anything.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "swell/engine/hdf5_file.hpp"
#include "swell_process.hpp"
#include "sweep_jobs.hpp"

using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using swell::testing::Outcome;

fs::path scratch() { return swell::testing::scratch_dir("swell_sweep"); }

Outcome sweep(const std::string& file, const std::string& out_dir, const std::vector<std::string>& extra = {},
              const std::string& env = "") {
  std::vector<std::string> args = {"sweep", file, "-j", "2", "-o", out_dir};
  args.insert(args.end(), extra.begin(), extra.end());
  return swell::testing::run_swell_in(scratch(), args, env);
}

std::string run_id_of(const fs::path& file) {  // random per run: equal ids mean one run's copies
  swell::h5::Handle f = swell::h5::open_file(file.string());
  return swell::h5::read_attribute_string(f.get(), "run_id");
}

std::string status_of(const fs::path& file) {
  swell::h5::Handle f = swell::h5::open_file(file.string());
  swell::h5::Handle s = swell::h5::open_group(f.get(), "summary");
  return swell::h5::read_attribute_string(s.get(), "status");
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

// The cores the sweep sees: those this process (and so its child) may run on.
int affinity_cores() {
  cpu_set_t set;
  EXPECT_EQ(sched_getaffinity(0, sizeof(set), &set), 0);
  return CPU_COUNT(&set);
}

const char* kTiny =
    "[system]\nn_per_side = 3\nbox_length = 0.00625\n[growth]\ntarget_volume_fraction = 0.07\n"
    "[output]\ninterval = 0.002\n";

// A fresh directory for one test, holding the tiny base config tiny.toml.
fs::path test_dir(const std::string& name) {
  const fs::path dir = scratch() / name;
  fs::create_directories(dir);
  write(dir / "tiny.toml", kTiny);
  return dir;
}

}  // namespace

TEST(Sweep, RunsEveryCaseAndSkipsCompleteOnesOnRerun) {
  const fs::path dir = test_dir("sweep1");
  write(dir / "sweep.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.01, 0.5, 2.0]\n"
                            "set = [\"rolling.mu=0.05\"]\n");
  const fs::path out = dir / "out";
  Outcome r = sweep((dir / "sweep.toml").string(), out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 cases, 3 run now, 0 copied, 0 failed"));
  for (const char* name : {"sliding.mu_0.01", "sliding.mu_0.5", "sliding.mu_2"}) {
    ASSERT_TRUE(fs::exists(out / (std::string(name) + ".h5"))) << name;
    EXPECT_EQ(status_of(out / (std::string(name) + ".h5")), "completed");
  }
  {  // the case's own value reached the run
    swell::h5::Handle f = swell::h5::open_file((out / "sliding.mu_0.5.h5").string());
    swell::h5::Handle g = swell::h5::open_group(f.get(), "parameters/sliding");
    EXPECT_EQ(swell::h5::read_attribute_double(g.get(), "mu_static"), 0.5);
    swell::h5::Handle rg = swell::h5::open_group(f.get(), "parameters/rolling");
    EXPECT_EQ(swell::h5::read_attribute_double(rg.get(), "mu_static"), 0.05);
  }
  const auto stamp = fs::last_write_time(out / "sliding.mu_0.5.h5");
  r = sweep((dir / "sweep.toml").string(), out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 cases, 0 run now"));
  EXPECT_THAT(r.err, HasSubstr("sliding.mu_0.5 done already"));
  EXPECT_EQ(fs::last_write_time(out / "sliding.mu_0.5.h5"), stamp);

  // A case whose file is incomplete (a run that was killed) runs again; the others are skipped.
  fs::remove(out / "sliding.mu_2.h5");
  write(out / "sliding.mu_2.h5", "cut off");
  r = sweep((dir / "sweep.toml").string(), out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 cases, 1 run now"));
  EXPECT_EQ(status_of(out / "sliding.mu_2.h5"), "completed");
}

// Without -j: one case per core, unless the last round would leave cores idle; then the fewest
// more at once that avoid it.
TEST(SweepJobs, EveryRoundKeepsEveryCoreBusy) {
  using swell::cli::balanced_jobs;
  EXPECT_EQ(balanced_jobs(11, 2), 3);  // the study: 3, 3, 3, 2 (at -j 2 the 11th runs alone)
  EXPECT_EQ(balanced_jobs(12, 2), 2);  // six rounds of two
  EXPECT_EQ(balanced_jobs(13, 2), 5);  // 5, 5, 3 (at 3 and 4 a last case would run alone)
  EXPECT_EQ(balanced_jobs(9, 4), 5);   // 5 and 4, not 4, 4 and a last case alone on 4 cores
  EXPECT_EQ(balanced_jobs(6, 4), 6);   // all at once rather than 4 and then 2 on 4 cores
  EXPECT_EQ(balanced_jobs(3, 8), 3);   // fewer cases than cores: one each
  EXPECT_EQ(balanced_jobs(0, 2), 1);
  EXPECT_EQ(balanced_jobs(7, 1), 1);   // one core: one at a time
  for (std::size_t cases = 1; cases <= 40; ++cases)
    for (int cores = 1; cores <= 8; ++cores) {
      const std::size_t j = static_cast<std::size_t>(balanced_jobs(cases, cores)), last = cases % j;
      EXPECT_TRUE(last == 0 || last >= static_cast<std::size_t>(std::min<std::size_t>(cores, cases)))
          << cases << " cases, " << cores << " cores, -j " << j;
      EXPECT_LE(j, std::max<std::size_t>(cases, 1));
      if (cases >= static_cast<std::size_t>(cores)) {
        EXPECT_GE(j, static_cast<std::size_t>(cores));
      }
    }
}

// The sweep says how many cases it runs at once, chosen as above for the cores it may use.
TEST(Sweep, WithoutJobsItRunsTheBalancedNumberAtOnce) {
  const fs::path dir = test_dir("sweep_jobs");
  write(dir / "sweep.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.1, 0.2, 0.3]\n");
  const int cores = affinity_cores();
  const Outcome r =
      swell::testing::run_swell_in(scratch(), {"sweep", (dir / "sweep.toml").string(), "-o", (dir / "out").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("3 cases to run, " + std::to_string(swell::cli::balanced_jobs(3, cores)) +
                                   " at a time on " + std::to_string(cores) + " core"));
  EXPECT_THAT(r.out, HasSubstr("3 cases, 3 run now"));
}

// More cases at once than cores only when they fit in memory together; else one per core.
TEST(Sweep, WithoutJobsItRunsOnePerCoreWhenMoreDoNotFit) {
  const int cores = affinity_cores();
  if (cores < 2 || cores > 16) GTEST_SKIP() << cores << " cores: one per core is balanced, or too many cases";
  const fs::path dir = test_dir("sweep_jobs_memory");
  std::string values;
  for (int k = 0; k <= cores; ++k) values += (k ? ", " : "") + std::to_string(0.1 * (k + 1));
  write(dir / "sweep.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalues = [" + values + "]\n");
  ASSERT_EQ(swell::cli::balanced_jobs(static_cast<std::size_t>(cores) + 1, cores), cores + 1);
  // A tiny case needs a little over 64 MiB by the estimate: `cores` of them fit, one more does not.
  const std::string limit = "SWELL_MEMORY_LIMIT=" + std::to_string(64 * cores + 32) + "M ";
  const Outcome r = swell::testing::run_swell_in(
      scratch(), {"sweep", (dir / "sweep.toml").string(), "-o", (dir / "out").string()}, limit);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr(std::to_string(cores + 1) + " cases to run, " + std::to_string(cores) + " at a time"));
}

// A changed base file changes every case's config: none of the old outputs counts as done.
TEST(Sweep, CasesRunAgainWhenTheBaseConfigChanged) {
  const fs::path dir = test_dir("sweep_changed");
  write(dir / "sweep.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.1, 0.2]\n");
  const fs::path out = dir / "out";
  Outcome r = sweep((dir / "sweep.toml").string(), out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string before = run_id_of(out / "sliding.mu_0.1.h5");
  write(dir / "tiny.toml", std::string(kTiny) + "[disorder]\nseed = 7\n");
  r = sweep((dir / "sweep.toml").string(), out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("2 cases, 2 run now, 0 copied"));
  EXPECT_NE(run_id_of(out / "sliding.mu_0.1.h5"), before);
}

// Two sweeps that share a case (the study's two sweeps share mu = 1, mu_r = mu_o = 0.1, written
// with their overrides in another order) run it once; a rerun restores a deleted copy from the
// other sweep's output without running it.
TEST(Sweep, SeveralSweepsRunTheCaseTheyShareOnce) {
  const fs::path dir = test_dir("sweep_shared");
  write(dir / "friction.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.5, 1.0]\n"
                               "set = [\"rolling.mu=0.1\"]\n");
  write(dir / "rolling.toml", "base = \"tiny.toml\"\nparameter = \"rolling.mu\"\nvalues = [0.0, 0.1]\n"
                              "set = [\"sliding.mu=1.0\"]\n");
  const fs::path out = dir / "out";
  Outcome r = swell::testing::run_swell_in(
      scratch(), {"sweep", (dir / "friction.toml").string(), (dir / "rolling.toml").string(), "-j", "2", "-o", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("friction.toml: 2 cases, 2 run now, 0 copied, 0 failed"));
  EXPECT_THAT(r.out, HasSubstr("rolling.toml: 2 cases, 1 run now, 1 copied, 0 failed"));
  EXPECT_THAT(r.err, HasSubstr("rolling/rolling.mu_0.1 is the same run as friction/sliding.mu_1: output copied"));
  const fs::path shared = out / "friction" / "sliding.mu_1.h5", copy = out / "rolling" / "rolling.mu_0.1.h5";
  ASSERT_EQ(status_of(copy), "completed");
  EXPECT_EQ(run_id_of(copy), run_id_of(shared));
  EXPECT_NE(run_id_of(out / "rolling" / "rolling.mu_0.h5"), run_id_of(shared));

  fs::remove(shared);
  // (--set between the files takes one value: rolling.toml stays a sweep file)
  r = swell::testing::run_swell_in(scratch(), {"sweep", (dir / "friction.toml").string(), "--set", "growth.rate=0.02",
                                               (dir / "rolling.toml").string(), "-o", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("friction.toml: 2 cases, 0 run now, 1 copied, 0 failed"));
  EXPECT_THAT(r.out, HasSubstr("rolling.toml: 2 cases, 0 run now, 0 copied, 0 failed"));
  EXPECT_EQ(run_id_of(shared), run_id_of(copy));

  // A copy that cannot be written (a directory in the way of its temporary file) is a failed case.
  fs::remove(copy);
  fs::create_directories(copy.string() + ".part/x");
  r = swell::testing::run_swell_in(
      scratch(), {"sweep", (dir / "friction.toml").string(), (dir / "rolling.toml").string(), "-o", out.string()});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_THAT(r.err, HasSubstr("rolling/rolling.mu_0.1: cannot copy the output of friction/sliding.mu_1"));
  EXPECT_THAT(r.out, HasSubstr("rolling.toml: 2 cases, 0 run now, 0 copied, 1 failed"));
  EXPECT_FALSE(fs::exists(copy));

  // Two sweep files with the same stem would write into one directory.
  fs::create_directories(dir / "other");
  fs::copy_file(dir / "friction.toml", dir / "other" / "friction.toml");
  write(dir / "other" / "tiny.toml", kTiny);
  r = swell::testing::run_swell_in(scratch(), {"sweep", (dir / "friction.toml").string(),
                                               (dir / "other" / "friction.toml").string(), "-o", out.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("would both write into"));
}

// SIGINT stops the running case (its file says "interrupted"), starts nothing more and copies
// nothing from the stopped run; the sweep exits with 128 + SIGINT.
TEST(Sweep, InterruptStopsTheRunningCaseAndStartsNoOther) {
  const fs::path dir = test_dir("sweep_interrupt");
  // Growth to nu = 0.5 at N = 64 takes minutes: the case is still running when the signal comes.
  write(dir / "long.toml", "[system]\nn_per_side = 4\nbox_length = 0.008333333333333333\n[growth]\n"
                           "target_volume_fraction = 0.5\n[output]\ninterval = 0.001\n");
  write(dir / "a.toml", "base = \"long.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.1, 0.2]\n");
  write(dir / "b.toml", "base = \"long.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.1]\n");
  const fs::path out = dir / "out";
  const std::string err_file = (dir / "err.txt").string(), out_file = (dir / "out.txt").string();
  const pid_t pid = swell::testing::spawn_swell(
      {"sweep", (dir / "a.toml").string(), (dir / "b.toml").string(), "-j", "1", "-o", out.string()}, out_file, err_file);
  ASSERT_GT(pid, 0);
  // after some samples are on disk
  EXPECT_EQ(swell::testing::exit_code_after_signal(pid, SIGINT, std::chrono::milliseconds(1500)), 128 + SIGINT);
  EXPECT_EQ(status_of(out / "a" / "sliding.mu_0.1.h5"), "interrupted");
  EXPECT_FALSE(fs::exists(out / "a" / "sliding.mu_0.2.h5")) << "started after the signal";
  EXPECT_FALSE(fs::exists(out / "b" / "sliding.mu_0.1.h5")) << "copied from an interrupted run";
  const std::string err = swell::testing::read_all(err_file);
  EXPECT_THAT(err, HasSubstr("a/sliding.mu_0.1 interrupted (exit code 130; a rerun runs it again)"));
  EXPECT_THAT(err, ::testing::Not(HasSubstr("a/sliding.mu_0.2 started")));
  const std::string summary = swell::testing::read_all(out_file);
  EXPECT_THAT(summary, HasSubstr("a.toml: 2 cases, 0 run now, 0 copied, 0 failed, 2 not done (interrupted)"));
  EXPECT_THAT(summary, HasSubstr("b.toml: 1 cases, 0 run now, 0 copied, 0 failed, 1 not done (interrupted)"));
}

TEST(Sweep, BadCaseIsRefusedBeforeAnythingRuns) {
  const fs::path dir = test_dir("sweep2");
  write(dir / "sweep.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.5, -1.0]\n");
  const fs::path out = dir / "out";
  Outcome r = sweep((dir / "sweep.toml").string(), out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("case 'sliding.mu_-1'"));
  EXPECT_THAT(r.err, HasSubstr("out of range"));
  EXPECT_FALSE(fs::exists(out / "sliding.mu_0.5.h5"));
  write(dir / "bad.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalue = [1]\n");
  r = sweep((dir / "bad.toml").string(), out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown key 'value'"));
}

// Memory is checked per case and for the cases that run at once (-j 2 here), before any starts.
TEST(Sweep, CasesThatDoNotFitInMemoryAreRefusedBeforeAnythingRuns) {
  const fs::path dir = test_dir("sweep_memory");
  write(dir / "huge.toml", "base = \"tiny.toml\"\nparameter = \"system.n_per_side\"\nvalues = [3, 1000]\n"
                           "set = [\"system.box_length=2.5\"]\n");
  const fs::path out = dir / "out";
  Outcome r = sweep((dir / "huge.toml").string(), out.string());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("case 'system.n_per_side_1000': config: system.n_per_side = 1000"));
  EXPECT_THAT(r.err, HasSubstr("of memory, more than the"));
  EXPECT_FALSE(fs::exists(out / "system.n_per_side_3.h5"));
  // Each tiny case needs a little over 64 MiB by the estimate; two at once do not fit in 100 MiB.
  write(dir / "pair.toml", "base = \"tiny.toml\"\nparameter = \"sliding.mu\"\nvalues = [0.1, 0.2]\n");
  r = sweep((dir / "pair.toml").string(), out.string(), {}, "SWELL_MEMORY_LIMIT=100M ");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("2 cases at once (-j 2) needs about"));
  EXPECT_THAT(r.err, HasSubstr("more than the 100 MiB SWELL_MEMORY_LIMIT"));
  EXPECT_FALSE(fs::exists(out / "sliding.mu_0.1.h5"));
}

TEST(Sweep, ShippedSweepFilesAreValid) {
  // The two sweeps of the study parse and reach the validation of their cases (an invalid
  // extra override then refuses them before anything runs).
  for (const char* file : {"sweep_friction.toml", "sweep_rolling.toml"}) {
    const Outcome r = sweep((fs::path(SWELL_SOURCE_DIR) / "examples" / file).string(), (scratch() / "never").string(),
                            {"--set", "growth.rate=-1"});
    EXPECT_EQ(r.code, 2) << file;
    EXPECT_THAT(r.err, HasSubstr("growth.rate = -1 is out of range")) << file;
  }
}

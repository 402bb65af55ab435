#include "sweep_command.hpp"

#include <fmt/format.h>
#include <fcntl.h>
#include <omp.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>
#include <toml++/toml.h>

#include "swell/engine/config.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/memory_estimate.hpp"
#include "sweep_jobs.hpp"

extern char** environ;

namespace swell::cli {
namespace fs = std::filesystem;

namespace {

std::atomic<int> g_sweep_stop{0};
extern "C" void on_sweep_signal(int signal) { g_sweep_stop.store(signal); }

std::string value_text(const toml::node& node) {
  if (auto d = node.as_floating_point()) return fmt::format("{}", d->get());
  if (auto i = node.as_integer()) return fmt::format("{}", i->get());
  if (auto b = node.as_boolean()) return b->get() ? "true" : "false";
  if (auto s = node.as_string()) return s->get();
  throw ConfigError("sweep: values must be numbers, booleans or strings");
}

// A run's file is complete when its summary says so and it was made from the same config (all
// keys resolved, so a changed base file counts) with the same kernel.
bool complete(const fs::path& file, const std::string& config_text, const std::string& kernel) {
  if (!fs::exists(file)) return false;
  try {
    h5::Handle f = h5::open_file(file.string());
    h5::Handle summary = h5::open_group(f.get(), "summary");
    if (h5::read_attribute_string(summary.get(), "status") != "completed") return false;
    return h5::read_attribute_string(f.get(), "config") == config_text &&
           h5::read_attribute_string(f.get(), "kernel") == kernel;
  } catch (const std::exception&) {
    return false;
  }
}

// Copies a complete output through a temporary name, so that an interruption leaves no file
// that could pass for complete; the log says where it came from.
void copy_output(const fs::path& from, const fs::path& to, const fs::path& log) {
  const fs::path part = to.string() + ".part";
  fs::copy_file(from, part, fs::copy_options::overwrite_existing);
  fs::rename(part, to);
  std::ofstream(log) << "not run: the same config and kernel as " << from.string() << ", whose output was copied\n";
}

// The last progress line of a case's log, shortened for the sweep's status display.
std::string last_progress(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.rfind("[", 0) == 0) last = line;
  return last;
}

}  // namespace

SweepPlan read_sweep(const std::string& path, const std::vector<std::string>& extra) {
  const std::string text = read_text_file(path);
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  for (const auto& [k, v] : root) {
    (void)v;
    const std::string key(k.str());
    if (key != "base" && key != "parameter" && key != "values" && key != "set" && key != "names")
      throw ConfigError(fmt::format("sweep {}: unknown key '{}' (keys: base, parameter, values, set, names)", path, key));
  }
  SweepPlan plan;
  const auto base = root["base"].value<std::string>();
  if (!base) throw ConfigError(fmt::format("sweep {}: 'base' (the config file of every case) is missing", path));
  plan.base_config = (fs::absolute(fs::path(path)).parent_path() / *base).lexically_normal().string();
  const auto parameter = root["parameter"].value<std::string>();
  if (!parameter) throw ConfigError(fmt::format("sweep {}: 'parameter' (the swept key, e.g. \"sliding.mu\") is missing", path));
  plan.parameter = *parameter;
  const toml::array* values = root["values"].as_array();
  if (!values || values->empty()) throw ConfigError(fmt::format("sweep {}: 'values' must be a non-empty array", path));
  std::vector<std::string> common;
  if (const toml::array* set = root["set"].as_array())
    for (const auto& node : *set) {
      const auto s = node.value<std::string>();
      if (!s) throw ConfigError(fmt::format("sweep {}: 'set' must be an array of \"section.key=value\" strings", path));
      common.push_back(*s);
    }
  const toml::array* names = root["names"].as_array();
  if (names && names->size() != values->size())
    throw ConfigError(fmt::format("sweep {}: 'names' has {} entries for {} values", path, names->size(), values->size()));
  std::map<std::string, int> seen;
  for (std::size_t k = 0; k < values->size(); ++k) {
    const std::string value = value_text(*values->get(k));
    SweepCase c;
    c.name = names ? value_text(*names->get(k)) : fmt::format("{}_{}", plan.parameter, value);
    if (seen[c.name]++) throw ConfigError(fmt::format("sweep {}: two cases are named '{}'", path, c.name));
    c.overrides = common;
    c.overrides.push_back(plan.parameter + "=" + value);
    c.overrides.insert(c.overrides.end(), extra.begin(), extra.end());
    plan.cases.push_back(c);
  }
  // Every case must be a valid run, that fits in memory on its own, before any starts.
  const std::string base_text = read_text_file(plan.base_config);
  for (auto& c : plan.cases) {
    try {
      const Config config = parse_config(base_text, c.overrides, plan.base_config);
      check_memory(config);
      c.estimated_bytes = estimated_run_bytes(config);
      c.config_text = to_toml(config);
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("sweep {} case '{}': {}", path, c.name, e.what()));
    }
  }
  return plan;
}

namespace {

// One case of one of the sweeps, where its files go, and what this invocation does with it.
struct Job {
  std::size_t sweep, index;
  std::string label;  // the case name, prefixed by its sweep's stem when there are several
  fs::path file, log;
  enum class Action { Skip, Run, Copy } action = Action::Run;
  std::size_t source = 0;  // for Copy: the job whose output it gets (run now or complete already)
  bool done = false, failed = false;
};

fs::path sweep_dir(const SweepArgs& args, const std::string& sweep) {
  const fs::path stem = fs::path(sweep).stem();
  if (args.sweeps.size() == 1) return args.output_dir.empty() ? fs::path("out") / stem : fs::path(args.output_dir);
  return (args.output_dir.empty() ? fs::path("out") : fs::path(args.output_dir)) / stem;
}

// Decides each job's action: skipped when its complete output exists, a copy when another job
// with the same config is complete or runs now (the first in order runs), run otherwise.
void plan_actions(std::vector<Job>& jobs, const std::vector<SweepPlan>& plans, const SweepArgs& args) {
  auto config_of = [&](const Job& j) -> const std::string& { return plans[j.sweep].cases[j.index].config_text; };
  for (auto& j : jobs)
    if (!args.force && complete(j.file, config_of(j), args.kernel)) j.action = Job::Action::Skip;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    if (jobs[k].action == Job::Action::Skip) continue;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (i == k || config_of(jobs[i]) != config_of(jobs[k])) continue;
      // the same run: copy from a complete one, else from the first of the group that runs
      if (jobs[i].action == Job::Action::Skip || (i < k && jobs[i].action == Job::Action::Run)) {
        jobs[k].action = Job::Action::Copy;
        jobs[k].source = i;
        break;
      }
    }
  }
}

}  // namespace

int sweep_command(const SweepArgs& args) {
  std::vector<SweepPlan> plans;
  try {
    for (const auto& file : args.sweeps) plans.push_back(read_sweep(file, args.overrides));
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  std::vector<fs::path> dirs;
  for (const auto& file : args.sweeps) {
    dirs.push_back(sweep_dir(args, file));
    const fs::path key = fs::absolute(dirs.back()).lexically_normal();
    for (std::size_t k = 0; k + 1 < dirs.size(); ++k)
      if (fs::absolute(dirs[k]).lexically_normal() == key) {
        std::fprintf(stderr, "swell: sweeps %s and %s would both write into %s (file stems must differ)\n",
                     args.sweeps[k].c_str(), file.c_str(), dirs.back().c_str());
        return 2;
      }
  }
  for (const auto& d : dirs) fs::create_directories(d);
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<Job> all;
  for (std::size_t s = 0; s < plans.size(); ++s)
    for (std::size_t k = 0; k < plans[s].cases.size(); ++k) {
      const std::string& name = plans[s].cases[k].name;
      const std::string label = plans.size() > 1 ? fs::path(args.sweeps[s]).stem().string() + "/" + name : name;
      all.push_back({s, k, label, dirs[s] / (name + ".h5"), dirs[s] / (name + ".log")});
    }
  plan_actions(all, plans, args);
  std::vector<std::size_t> todo;
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (all[k].action == Job::Action::Skip)
      std::fprintf(stderr, "swell sweep: %s done already (%s), skipped\n", all[k].label.c_str(), all[k].file.c_str());
    if (all[k].action == Job::Action::Run) todo.push_back(k);
  }
  // The cases run `jobs` at a time: the largest `jobs` of them must fit together. Without -j,
  // one per core, or a few more where that keeps every core busy to the end (sweep_jobs.hpp)
  // and they fit.
  const int cores = omp_get_num_procs();  // as `swell run --threads`: the cores this process may use
  int jobs = args.jobs;
  try {
    std::vector<double> sizes;
    for (const auto k : todo) sizes.push_back(plans[all[k].sweep].cases[all[k].index].estimated_bytes);
    std::sort(sizes.rbegin(), sizes.rend());
    auto together = [&](int j) {
      double bytes = 0;
      for (std::size_t k = 0; k < sizes.size() && k < static_cast<std::size_t>(j); ++k) bytes += sizes[k];
      return bytes;
    };
    const auto limit = available_memory();
    if (jobs == 0) {
      jobs = balanced_jobs(todo.size(), cores);
      if (jobs > cores && limit && together(jobs) > limit->bytes) jobs = cores;
    }
    if (limit)
      check_memory(together(jobs), *limit, fmt::format("sweep {}: {} cases at once (-j {})", fmt::join(args.sweeps, ", "),
                                                       std::min<std::size_t>(sizes.size(), jobs), jobs));
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  if (!args.quiet && !todo.empty())
    std::fprintf(stderr, "swell sweep: %zu case%s to run, %d at a time on %d core%s\n", todo.size(),
                 todo.size() > 1 ? "s" : "", std::min<int>(jobs, static_cast<int>(todo.size())), cores,
                 cores > 1 ? "s" : "");
  // Gives the copies of `source` its output (a copy that cannot be written counts as failed).
  auto copy_from = [&](std::size_t source) {
    for (auto& j : all) {
      if (j.action != Job::Action::Copy || j.source != source || j.done) continue;
      try {
        copy_output(all[source].file, j.file, j.log);
        j.done = true;
        if (!args.quiet)
          std::fprintf(stderr, "swell sweep: %s is the same run as %s: output copied\n", j.label.c_str(),
                       all[source].label.c_str());
      } catch (const std::exception& e) {
        j.failed = true;
        std::fprintf(stderr, "swell sweep: %s: cannot copy the output of %s: %s\n", j.label.c_str(),
                     all[source].label.c_str(), e.what());
      }
    }
  };
  // Copies of outputs that are complete already need no wait.
  for (std::size_t k = 0; k < all.size(); ++k)
    if (all[k].action == Job::Action::Skip) copy_from(k);

  std::signal(SIGINT, on_sweep_signal);
  std::signal(SIGTERM, on_sweep_signal);
  struct Running {
    pid_t pid;
    std::size_t job;
  };
  std::vector<Running> running;
  std::size_t next = 0;
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  while (next < todo.size() || !running.empty()) {
    while (!g_sweep_stop && next < todo.size() && static_cast<int>(running.size()) < jobs) {
      Job& job = all[todo[next]];
      const SweepCase& c = plans[job.sweep].cases[job.index];
      std::vector<std::string> argv_s = {self, "run", plans[job.sweep].base_config, "-o", job.file.string(), "--force",
                                         "--threads", "1", "--kernel", args.kernel};
      for (const auto& o : c.overrides) argv_s.insert(argv_s.end(), {"--set", o});
      std::vector<char*> argv;
      for (auto& a : argv_s) argv.push_back(a.data());
      argv.push_back(nullptr);
      posix_spawn_file_actions_t io;
      posix_spawn_file_actions_init(&io);
      posix_spawn_file_actions_addopen(&io, 1, "/dev/null", O_WRONLY, 0);
      posix_spawn_file_actions_addopen(&io, 2, job.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      pid_t pid;
      const int rc = posix_spawn(&pid, self.c_str(), &io, nullptr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&io);
      if (rc != 0) {
        std::fprintf(stderr, "swell sweep: cannot start case %s\n", job.label.c_str());
        job.failed = true;
      } else {
        running.push_back({pid, todo[next]});
        if (!args.quiet) std::fprintf(stderr, "swell sweep: %s started (log %s)\n", job.label.c_str(), job.log.c_str());
      }
      ++next;
    }
    if (g_sweep_stop)
      for (const auto& r : running) kill(r.pid, g_sweep_stop.load());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    for (std::size_t k = 0; k < running.size();) {
      int status = 0;
      if (waitpid(running[k].pid, &status, WNOHANG) == running[k].pid) {
        Job& job = all[running[k].job];
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        if (code == 0) {
          job.done = true;
          if (!args.quiet) std::fprintf(stderr, "swell sweep: %s completed\n", job.label.c_str());
          copy_from(running[k].job);
        } else if (g_sweep_stop) {  // stopped by the signal passed on to it: not done, not failed
          std::fprintf(stderr, "swell sweep: %s interrupted (exit code %d; a rerun runs it again)\n", job.label.c_str(),
                       code);
        } else {
          job.failed = true;
          std::fprintf(stderr, "swell sweep: %s stopped with exit code %d (see %s)\n", job.label.c_str(), code,
                       job.log.c_str());
        }
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
      } else {
        ++k;
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (!args.quiet && now - last_report > std::chrono::seconds(5) && !running.empty()) {
      last_report = now;
      for (const auto& r : running)
        std::fprintf(stderr, "  %-24s %s\n", all[r.job].label.c_str(), last_progress(all[r.job].log).c_str());
    }
    if (g_sweep_stop && next < todo.size()) next = todo.size();  // start nothing more
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int failures = 0;
  for (std::size_t s = 0; s < plans.size(); ++s) {
    int cases = 0, skipped = 0, ran = 0, copied = 0, failed = 0;
    for (const auto& j : all) {
      if (j.sweep != s) continue;
      ++cases;
      skipped += j.action == Job::Action::Skip;
      ran += j.action == Job::Action::Run && j.done;
      copied += j.action == Job::Action::Copy && j.done;
      // a copy whose source failed is missing too
      failed += j.failed || (j.action == Job::Action::Copy && !j.done && all[j.source].failed);
    }
    failures += failed;
    const int left = cases - skipped - ran - copied - failed;  // interrupted, or never started after the signal
    std::printf("%s", fmt::format("sweep {}: {} cases, {} run now, {} copied, {} failed{}, {:.1f} s, outputs in {}\n",
                                  args.sweeps[s], cases, ran, copied, failed,
                                  left ? fmt::format(", {} not done (interrupted)", left) : "", wall, dirs[s].string())
                          .c_str());
  }
  if (g_sweep_stop) return 128 + g_sweep_stop.load();
  return failures ? 3 : 0;
}

}  // namespace swell::cli

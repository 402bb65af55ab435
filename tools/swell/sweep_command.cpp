#include "sweep_command.hpp"

#include <fmt/format.h>
#include <fcntl.h>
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

// A run's file is complete when its summary says so and it was made with the same overrides.
bool complete(const fs::path& file, const std::vector<std::string>& overrides) {
  if (!fs::exists(file)) return false;
  try {
    h5::Handle f = h5::open_file(file.string());
    h5::Handle summary = h5::open_group(f.get(), "summary");
    if (h5::read_attribute_string(summary.get(), "status") != "completed") return false;
    std::string expected;
    for (const auto& o : overrides) expected += (expected.empty() ? "" : "\n") + o;
    return h5::read_attribute_string(f.get(), "overrides") == expected;
  } catch (const std::exception&) {
    return false;
  }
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
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("sweep {} case '{}': {}", path, c.name, e.what()));
    }
  }
  return plan;
}

int sweep_command(const SweepArgs& args) {
  SweepPlan plan;
  try {
    plan = read_sweep(args.sweep, args.overrides);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }
  const fs::path dir = args.output_dir.empty() ? fs::path("out") / fs::path(args.sweep).stem() : fs::path(args.output_dir);
  fs::create_directories(dir);
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const int jobs = args.jobs > 0 ? args.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  struct Running {
    pid_t pid;
    std::size_t index;
  };
  std::vector<std::size_t> todo;
  for (std::size_t k = 0; k < plan.cases.size(); ++k) {
    const fs::path file = dir / (plan.cases[k].name + ".h5");
    if (!args.force && complete(file, plan.cases[k].overrides)) {
      std::fprintf(stderr, "swell sweep: %s done already (%s), skipped\n", plan.cases[k].name.c_str(), file.c_str());
      continue;
    }
    todo.push_back(k);
  }
  // The cases run `jobs` at a time: the largest `jobs` of them must fit together.
  try {
    std::vector<double> sizes;
    for (const auto k : todo) sizes.push_back(plan.cases[k].estimated_bytes);
    std::sort(sizes.rbegin(), sizes.rend());
    double together = 0;
    for (std::size_t k = 0; k < sizes.size() && k < static_cast<std::size_t>(jobs); ++k) together += sizes[k];
    if (const auto limit = available_memory())
      check_memory(together, *limit, fmt::format("sweep {}: {} cases at once (-j {})", args.sweep,
                                                 std::min<std::size_t>(sizes.size(), jobs), jobs));
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "swell: %s\n", e.what());
    return 2;
  }

  std::signal(SIGINT, on_sweep_signal);
  std::signal(SIGTERM, on_sweep_signal);
  std::vector<Running> running;
  std::size_t next = 0;
  int failures = 0;
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  while (next < todo.size() || !running.empty()) {
    while (!g_sweep_stop && next < todo.size() && static_cast<int>(running.size()) < jobs) {
      const SweepCase& c = plan.cases[todo[next]];
      const fs::path file = dir / (c.name + ".h5"), log = dir / (c.name + ".log");
      std::vector<std::string> argv_s = {self, "run", plan.base_config, "-o", file.string(), "--force",
                                         "--threads", "1", "--kernel", args.kernel};
      for (const auto& o : c.overrides) argv_s.insert(argv_s.end(), {"--set", o});
      std::vector<char*> argv;
      for (auto& a : argv_s) argv.push_back(a.data());
      argv.push_back(nullptr);
      posix_spawn_file_actions_t io;
      posix_spawn_file_actions_init(&io);
      posix_spawn_file_actions_addopen(&io, 1, "/dev/null", O_WRONLY, 0);
      posix_spawn_file_actions_addopen(&io, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      pid_t pid;
      const int rc = posix_spawn(&pid, self.c_str(), &io, nullptr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&io);
      if (rc != 0) {
        std::fprintf(stderr, "swell sweep: cannot start case %s\n", c.name.c_str());
        ++failures;
      } else {
        running.push_back({pid, todo[next]});
        if (!args.quiet) std::fprintf(stderr, "swell sweep: %s started (log %s)\n", c.name.c_str(), log.c_str());
      }
      ++next;
    }
    if (g_sweep_stop)
      for (const auto& r : running) kill(r.pid, g_sweep_stop.load());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    for (std::size_t k = 0; k < running.size();) {
      int status = 0;
      if (waitpid(running[k].pid, &status, WNOHANG) == running[k].pid) {
        const SweepCase& c = plan.cases[running[k].index];
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        if (code == 0) {
          if (!args.quiet) std::fprintf(stderr, "swell sweep: %s completed\n", c.name.c_str());
        } else {
          ++failures;
          std::fprintf(stderr, "swell sweep: %s stopped with exit code %d (see %s)\n", c.name.c_str(), code,
                       (dir / (c.name + ".log")).c_str());
        }
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
      } else {
        ++k;
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (!args.quiet && now - last_report > std::chrono::seconds(5) && !running.empty()) {
      last_report = now;
      for (const auto& r : running) {
        const std::string line = last_progress(dir / (plan.cases[r.index].name + ".log"));
        std::fprintf(stderr, "  %-24s %s\n", plan.cases[r.index].name.c_str(), line.c_str());
      }
    }
    if (g_sweep_stop && next < todo.size()) next = todo.size();  // start nothing more
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s", fmt::format("sweep {}: {} cases, {} run now, {} failed, {:.1f} s, outputs in {}\n", args.sweep,
                                plan.cases.size(), todo.size(), failures, wall, dir.string())
                        .c_str());
  if (g_sweep_stop) return 128 + g_sweep_stop.load();
  return failures ? 3 : 0;
}

}  // namespace swell::cli

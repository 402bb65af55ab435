#pragma once
// Running the swell program from a test: a per-process scratch directory, one call that runs
// `swell ARGS...` and returns its exit code and both output streams, and one that starts it in
// the background, for tests that signal or kill it (test_cli, test_sweep, test_resume_cli).
#include <fcntl.h>
#include <spawn.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern char** environ;

namespace swell::testing {

struct Outcome {
  int code;
  std::string out, err;
};

// temp/NAME_PID, created: concurrent test processes never share files.
inline std::filesystem::path scratch_dir(const std::string& name) {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Runs SWELL_BINARY with `args` (each quoted) in the shell, with `env` (e.g. "VAR=value ") before
// the command; the streams go through files in `dir`.
inline Outcome run_swell_in(const std::filesystem::path& dir, const std::vector<std::string>& args,
                            const std::string& env = "") {
  std::string cmd = env + "'" + SWELL_BINARY + "'";
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " >'" + (dir / "out.txt").string() + "' 2>'" + (dir / "err.txt").string() + "'";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_all(dir / "out.txt"), read_all(dir / "err.txt")};
}

// Starts SWELL_BINARY with `args`, stdout and stderr into the given files ("" for stderr: this
// process's); returns its pid, or -1 if it could not start.
inline pid_t spawn_swell(const std::vector<std::string>& args, const std::string& out = "/dev/null",
                         const std::string& err = "/dev/null") {
  std::vector<std::string> all = {SWELL_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (!err.empty()) posix_spawn_file_actions_addopen(&io, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  if (posix_spawn(&pid, SWELL_BINARY, &io, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&io);
  return pid;
}

// Sends `signal` to the process `pid` after `wait`, waits for it to end and returns its exit
// code (-1 if it did not exit normally, e.g. was killed by the signal).
inline int exit_code_after_signal(pid_t pid, int signal, std::chrono::milliseconds wait) {
  std::this_thread::sleep_for(wait);
  if (::kill(pid, signal) != 0) return -1;
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

}  // namespace swell::testing

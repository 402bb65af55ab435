#pragma once
// Running the swell program from a test: a per-process scratch directory, and one call that
// runs `swell ARGS...` and returns its exit code and both output streams (test_cli, test_sweep,
// test_resume_cli).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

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

}  // namespace swell::testing

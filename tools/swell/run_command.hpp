#pragma once
#include <string>
#include <vector>

namespace swell {
extern const char* const kVersionString;
}

namespace swell::cli {

struct RunArgs {
  std::string config, output, kernel = "simd";
  std::vector<std::string> overrides;
  int threads = 0;
  bool quiet = false, force = false;
};

// Exit codes: 0 completed, 2 bad input (nothing written), 3 numerical failure (file valid),
// 128 + signal when interrupted (file valid).
int run_command(const RunArgs& args);

}  // namespace swell::cli

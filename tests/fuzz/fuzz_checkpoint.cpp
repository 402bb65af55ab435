// libFuzzer target: the checkpoint reader (checkpoint_input.hpp). Any problem the entry point
// reports aborts, which libFuzzer records as a crash with its input.
#include <cstdio>
#include <cstdlib>

#include "checkpoint_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string problem = swell::fuzz::checkpoint_input_problem(data, size);
  if (!problem.empty()) {
    std::fprintf(stderr, "fuzz_checkpoint finding: %s\n", problem.c_str());
    std::abort();
  }
  return 0;
}

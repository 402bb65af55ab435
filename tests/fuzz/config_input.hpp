#pragma once
// The config parser as the fuzzer sees it, shared by the libFuzzer target (fuzz_config.cpp) and
// the g++ regression test (tests/test_fuzz_regressions.cpp), so a saved crashing input is replayed
// through exactly the code path that found it.
//
// Input bytes: TOML text, then optionally a NUL byte and `--set` override lines separated by
// '\n' (empty lines are skipped). Seeds without a NUL are plain config files.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace swell::fuzz {

struct ConfigInput {
  std::string toml;
  std::vector<std::string> overrides;
};
ConfigInput split_config_input(const std::uint8_t* data, std::size_t size);

// Empty when the input is handled correctly: parse_config either throws ConfigError, or returns
// a config that passes validate(), has finite positive derived quantities (volume fraction in
// (0, 1), contact duration, stability limit, time step below it) and parses back from to_toml()
// to the same values. Otherwise a description of the finding. Crashes and sanitizer reports are
// not caught here: they end the process, which is what the fuzzer and the test detect.
std::string config_input_problem(const std::uint8_t* data, std::size_t size);

}  // namespace swell::fuzz

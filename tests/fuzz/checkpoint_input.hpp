#pragma once
// The checkpoint reader as the fuzzer sees it, shared by the libFuzzer target
// (fuzz_checkpoint.cpp) and the g++ regression test (tests/test_fuzz_regressions.cpp).
//
// Input bytes: the whole content of a checkpoint file. They are written to a private temporary
// file (HDF5 reads files, not memory) and given to swell::read_checkpoint.
#include <cstddef>
#include <cstdint>
#include <string>

namespace swell::fuzz {

// Empty when the input is handled correctly: read_checkpoint either throws CheckpointError, or
// returns a checkpoint from which restore_simulation builds a simulation that takes a step.
// Otherwise a description of the finding (another exception type, or a checkpoint accepted but
// unusable). Crashes and sanitizer reports end the process, which the fuzzer and test detect.
std::string checkpoint_input_problem(const std::uint8_t* data, std::size_t size);

}  // namespace swell::fuzz

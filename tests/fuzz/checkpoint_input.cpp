#include "checkpoint_input.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <typeinfo>

#include "swell/engine/checkpoint.hpp"

namespace swell::fuzz {
namespace {

// One file per process, rewritten for every input, in the memory-backed /dev/shm when it exists.
std::string scratch_path() {
  const std::filesystem::path dir =
      std::filesystem::is_directory("/dev/shm") ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path();
  return (dir / ("swell_fuzz_checkpoint_" + std::to_string(::getpid()) + ".h5")).string();
}

}  // namespace

std::string checkpoint_input_problem(const std::uint8_t* data, std::size_t size) {
  static const std::string path = scratch_path();
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    const bool written = size == 0 || std::fwrite(data, 1, size, f) == size;
    std::fclose(f);
    if (!written) return "could not write the scratch file " + path;
  } else {
    return "could not create the scratch file " + path;
  }
  try {
    const Checkpoint checkpoint = read_checkpoint(path);
    // Accepted: it must be a state the engine can continue from.
    Simulation sim = restore_simulation(checkpoint);
    sim.step();
  } catch (const CheckpointError&) {
    return "";
  } catch (const NumericalError&) {
    return "";  // a valid state that the law itself stops (e.g. an overlap beyond the limit)
  } catch (const std::exception& e) {
    return fmt::format("{}: {}", typeid(e).name(), e.what());
  } catch (...) {
    return "an exception that is not a std::exception";
  }
  return "";
}

}  // namespace swell::fuzz

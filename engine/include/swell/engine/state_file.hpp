#pragma once
// Reading the final state of a run's HDF5 file back into a Simulation: the particles (ids,
// positions, radii, velocities, angular velocities) and the history of the touching pairs.
// Used by the benchmarks to start from cached packings.
#include <string>

#include "swell/engine/simulation.hpp"

namespace swell {

// Replaces the state of `sim` (whose config must have the same N and box) with /final of the
// file, and continues in `phase` (the growth goes on from the file's solid fraction).
// Throws h5::Hdf5Error or ConfigError with a message naming the file.
void load_final_state(Simulation& sim, const std::string& path, Phase phase);

}  // namespace swell

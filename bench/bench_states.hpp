#pragma once
// Simulations for the benchmarks, made from the state files of bench/peers/make_states.sh (or
// any run's HDF5 file with a /final group).
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "swell/engine/config.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/engine/state_file.hpp"

namespace swell::bench {

// The state of `path` with the config stored in the file. Growth goes on to 0.75; a state
// already there relaxes at constant radius instead.
inline std::unique_ptr<Simulation> from_state(const std::string& path, KernelKind kernel) {
  std::string config_text;
  {
    h5::Handle file = h5::open_file(path);
    config_text = h5::read_attribute_string(file.get(), "config");
  }
  auto sim = std::make_unique<Simulation>(
      parse_config(config_text, {"growth.target_volume_fraction=0.75", "relaxation.duration=1e6"}), kernel);
  load_final_state(*sim, path, Phase::Growth);
  if (sim->actual_volume_fraction() >= 0.75 * (1 - 1e-12)) load_final_state(*sim, path, Phase::Relaxation);
  return sim;
}

// The packing of `small` repeated copies^3 times in a box `copies` times larger: periodic, so
// the copies join without seams. Ids are renumbered; contact history starts afresh (delta_max
// from the current overlap), which is a representative load for timing, not the same state.
inline std::unique_ptr<Simulation> tiled(const Simulation& small, int copies) {
  Config c = small.config();
  c.system.n_per_side *= copies;
  c.system.box_length *= copies;
  auto big = std::make_unique<Simulation>(c, small.kernel());
  const Particles& a = small.particles();
  Particles& b = big->mutable_particles();
  const double L = small.config().system.box_length;
  std::size_t k = 0;
  for (int tz = 0; tz < copies; ++tz)
    for (int ty = 0; ty < copies; ++ty)
      for (int tx = 0; tx < copies; ++tx)
        for (std::size_t q = 0; q < a.size(); ++q, ++k) {
          b.id[k] = static_cast<std::int32_t>(k);
          b.x[k] = a.x[q] - L * std::floor(a.x[q] / L) + tx * L;
          b.y[k] = a.y[q] - L * std::floor(a.y[q] / L) + ty * L;
          b.z[k] = a.z[q] - L * std::floor(a.z[q] / L) + tz * L;
          b.vx[k] = a.vx[q], b.vy[k] = a.vy[q], b.vz[k] = a.vz[q];
          b.wx[k] = a.wx[q], b.wy[k] = a.wy[q], b.wz[k] = a.wz[q];
          b.set_radius(k, a.radius[q], c.system.density);
        }
  big->replace_history({}, ContactTable{});
  big->adopt_state(small.time(), small.phase());
  return big;
}

}  // namespace swell::bench

#include "swell/engine/state_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

#include "swell/engine/hdf5_file.hpp"

namespace swell {

void load_final_state(Simulation& sim, const std::string& path, Phase phase) {
  h5::Handle file = h5::open_file(path);
  if (!h5::exists(file.get(), "final/particles"))
    throw h5::Hdf5Error(fmt::format("'{}' has no final state (/final/particles)", path));
  h5::Handle pg = h5::open_group(file.get(), "final/particles");
  const auto id = h5::read_dataset_int(pg.get(), "id");
  const auto pos = h5::read_dataset_double(pg.get(), "position_unwrapped");
  const auto vel = h5::read_dataset_double(pg.get(), "velocity");
  const auto ang = h5::read_dataset_double(pg.get(), "angular_velocity");
  const auto radius = h5::read_dataset_double(pg.get(), "radius");
  Particles& p = sim.mutable_particles();
  const std::size_t n = p.size();
  if (id.size() != n || pos.size() != 3 * n || vel.size() != 3 * n || ang.size() != 3 * n || radius.size() != n)
    throw ConfigError(fmt::format("'{}' holds {} particles, the config {}", path, id.size(), n));
  const double density = sim.config().system.density;
  for (std::size_t k = 0; k < n; ++k) {
    p.id[k] = static_cast<std::int32_t>(id[k]);
    p.x[k] = pos[3 * k], p.y[k] = pos[3 * k + 1], p.z[k] = pos[3 * k + 2];
    p.vx[k] = vel[3 * k], p.vy[k] = vel[3 * k + 1], p.vz[k] = vel[3 * k + 2];
    p.wx[k] = ang[3 * k], p.wy[k] = ang[3 * k + 1], p.wz[k] = ang[3 * k + 2];
    p.set_radius(k, radius[k], density);
  }
  // The pair list is rebuilt from the positions; the history of touching pairs is put into a
  // table keyed by the stored pairs, then merged into the new list.
  h5::Handle cg = h5::open_group(file.get(), "final/contacts");
  const auto pairs = h5::read_dataset_int(cg.get(), "pair");
  const auto max_overlap = h5::read_dataset_double(cg.get(), "max_overlap");
  const auto slide = h5::read_dataset_double(cg.get(), "sliding_spring");
  const auto roll = h5::read_dataset_double(cg.get(), "rolling_spring");
  const auto twist = h5::read_dataset_double(cg.get(), "torsion_spring");
  const std::size_t c = max_overlap.size();
  std::vector<std::uint64_t> keys(c);
  for (std::size_t q = 0; q < c; ++q)
    keys[q] = pair_key(static_cast<std::int32_t>(pairs[2 * q]), static_cast<std::int32_t>(pairs[2 * q + 1]));
  std::vector<std::size_t> order(c);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  ContactTable stored;
  stored.resize(c);
  std::vector<std::uint64_t> sorted_keys(c);
  for (std::size_t r = 0; r < c; ++r) {
    const std::size_t q = order[r];
    sorted_keys[r] = keys[q];
    stored.at(kernels::kMaxOverlap, r) = max_overlap[q];
    for (std::size_t c3 = 0; c3 < 3; ++c3) {
      stored.at(kernels::kSlideX + c3, r) = slide[3 * q + c3];
      stored.at(kernels::kRollX + c3, r) = roll[3 * q + c3];
      stored.at(kernels::kTwistX + c3, r) = twist[3 * q + c3];
    }
  }
  sim.replace_history(sorted_keys, stored);
  h5::Handle fin = h5::open_group(file.get(), "final");
  sim.adopt_state(h5::read_attribute_double(fin.get(), "time"), phase);
}

}  // namespace swell

// Simulation::export_state / from_state: the state as a plain struct, for checkpoints. Kept out
// of simulation.cpp so that the time step and its snapshot can change independently.
#include <fmt/format.h>

#include <stdexcept>

#include "swell/engine/simulation.hpp"

namespace swell {

SimulationState Simulation::export_state() const {
  SimulationState s;
  s.particles = particles_;
  s.pairs = pairs_.export_state();
  s.neighbors = neighbors_.export_state();
  // In key order, as the pair list exports itself: the storage order is not part of the state.
  // Every key is in both lists, so the merge copies every row into its key-order place.
  if (pairs_.by_key().empty()) {
    s.history = history_;
    s.results = results_;
  } else {
    const std::vector<std::int32_t> in_key_order;
    const KeyedRows exported{s.pairs.keys, in_key_order};
    if (history_keyed_apart_) s.history = history_;  // keyed by history_keys_, not by the pair list
    else s.history.merge_from(history_, pairs_.rows(), exported);
    s.results.merge_from(results_, pairs_.rows(), exported);
  }
  s.history_keys = history_keys_;
  s.history_keyed_apart = history_keyed_apart_;
  s.next_reorder_step = next_reorder_step_;
  s.reorders = reorders_;
  s.phase = phase_;
  s.time = time_;
  s.phase_start = phase_start_;
  s.dt = dt_;
  s.volume_fraction = volume_fraction_;
  s.min_radius = min_radius_;
  s.steps = steps_;
  return s;
}

Simulation Simulation::from_state(Config config, KernelKind kernel, SimulationState state) {
  return Simulation(std::move(config), kernel, std::move(state));
}

namespace {
void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("simulation state: " + what);
}
}  // namespace

Simulation::Simulation(Config config, KernelKind kernel, SimulationState&& s)
    : config_(std::move(config)), kernel_(kernel) {
  validate(config_);
  const std::size_t n = s.particles.size();
  require(static_cast<std::int64_t>(n) == config_.particle_count(),
          fmt::format("{} particles for a config of {}", n, config_.particle_count()));
  for (const auto* a : {&s.particles.x, &s.particles.y, &s.particles.z, &s.particles.vx, &s.particles.vy,
                        &s.particles.vz, &s.particles.wx, &s.particles.wy, &s.particles.wz, &s.particles.fx,
                        &s.particles.fy, &s.particles.fz, &s.particles.tx, &s.particles.ty, &s.particles.tz,
                        &s.particles.radius, &s.particles.mass, &s.particles.inv_mass, &s.particles.inv_inertia})
    require(a->size() == n, "particle arrays differ in length");
  const std::size_t m = s.pairs.keys.size();
  require(s.pairs.first.size() == m && s.pairs.second.size() == m, "pair arrays differ in length");
  require(s.pairs.x0.size() == n && s.pairs.y0.size() == n && s.pairs.z0.size() == n && s.pairs.r0.size() == n,
          "pair-list build positions do not match the particle count");
  const auto& w = s.neighbors;
  require(w.first.size() == w.keys.size() && w.second.size() == w.keys.size(), "neighbour arrays differ in length");
  require(w.x0.size() == n && w.y0.size() == n && w.z0.size() == n && w.r0.size() == n,
          "neighbour-list build positions do not match the particle count");
  require(s.results.flags.size() == m && s.results.size() == m && s.results.overlap.size() == m,
          "pair results do not match the pair list");
  const std::size_t rows = s.history_keyed_apart ? s.history_keys.size() : m;
  require(s.history.size() == rows, "history rows do not match their keys");
  // The overlap check and D3 take the smallest radius from min_radius, not from the radii.
  require(s.min_radius == s.particles.smallest_radius(),
          fmt::format("min_radius = {} is not the smallest particle radius", s.min_radius));
  particles_ = std::move(s.particles);
  pairs_.import_state(s.pairs);
  neighbors_.import_state(s.neighbors);
  history_ = std::move(s.history);
  results_ = std::move(s.results);
  history_keys_ = std::move(s.history_keys);
  history_keyed_apart_ = s.history_keyed_apart;
  next_reorder_step_ = s.next_reorder_step;
  reorders_ = s.reorders;
  phase_ = s.phase;
  time_ = s.time;
  phase_start_ = s.phase_start;
  dt_ = s.dt;
  volume_fraction_ = s.volume_fraction;
  min_radius_ = s.min_radius;
  steps_ = s.steps;
  forget_zeroed_pairs();  // the state may have been written or edited by anyone
}

}  // namespace swell

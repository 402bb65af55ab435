#include "swell/engine/simulation.hpp"

#include <fmt/format.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <iterator>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <xsimd/xsimd.hpp>
#if defined(__AVX2__)
#include <x86intrin.h>
#endif

#include "particle_rows.hpp"
#include "swell/engine/random.hpp"
#include "swell/engine/stability.hpp"
#include "swell/kernels/contact_loop.hpp"
#include "swell/kernels/packed.hpp"
#include "swell/kernels/touching_list.hpp"
#include "swell/kernels/reference.hpp"

namespace swell {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::Mixing: return "mixing";
    case Phase::Growth: return "growth";
    case Phase::Relaxation: return "relaxation";
    case Phase::Done: return "done";
  }
  return "?";
}

KernelKind parse_kernel_kind(const std::string& name) {
  if (name == "reference") return KernelKind::Reference;
  if (name == "simd") return KernelKind::Simd;
  if (name == "simd-avx2" && kernels::simd_available(kernels::SimdArch::Avx2)) return KernelKind::SimdAvx2;
  if (name == "simd-avx512" && kernels::simd_available(kernels::SimdArch::Avx512)) return KernelKind::SimdAvx512;
  std::string allowed = "reference, simd";
  if (kernels::simd_available(kernels::SimdArch::Avx2)) allowed += ", simd-avx2";
  if (kernels::simd_available(kernels::SimdArch::Avx512)) allowed += ", simd-avx512";
  throw ConfigError(fmt::format("--kernel {}: unknown or not compiled in (this build has: {})", name, allowed));
}

const char* kernel_name(KernelKind kind) {
  switch (kind) {
    case KernelKind::Reference: return "reference";
    case KernelKind::Simd: return "simd";
    case KernelKind::SimdAvx2: return "simd-avx2";
    case KernelKind::SimdAvx512: return "simd-avx512";
  }
  return "?";
}

Simulation::Simulation(Config config, KernelKind kernel) : config_(std::move(config)), kernel_(kernel) {
  validate(config_);
  initialize_lattice();
  initialize_velocities();
  phase_ = config_.disorder.duration > 0.0 ? Phase::Mixing : Phase::Growth;
  rebuild_pairs(true);
  compute_forces(0.0);
}

double Simulation::lattice_spacing() const {
  return config_.system.box_length / static_cast<double>(config_.system.n_per_side);
}

void Simulation::initialize_lattice() {
  const auto n = config_.system.n_per_side;
  const double spacing = lattice_spacing();
  particles_.resize(static_cast<std::size_t>(n * n * n));
  std::size_t k = 0;
  for (std::int64_t iz = 0; iz < n; ++iz)
    for (std::int64_t iy = 0; iy < n; ++iy)
      for (std::int64_t ix = 0; ix < n; ++ix, ++k) {
        particles_.id[k] = static_cast<std::int32_t>(k);
        particles_.x[k] = (static_cast<double>(ix) + 0.5) * spacing;
        particles_.y[k] = (static_cast<double>(iy) + 0.5) * spacing;
        particles_.z[k] = (static_cast<double>(iz) + 0.5) * spacing;
        particles_.set_radius(k, config_.system.radius, config_.system.density);
      }
  min_radius_ = config_.system.radius;
  volume_fraction_ = config_.initial_volume_fraction();
}

void Simulation::initialize_velocities() {
  // G2: Gaussian components keyed by (seed, id), momentum removed, scaled to the RMS speed.
  Particles& p = particles_;
  const std::size_t n = p.size();
  const std::uint64_t seed = config_.disorder.seed;
  double px = 0, py = 0, pz = 0, m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto id = static_cast<std::uint64_t>(p.id[k]);
    p.vx[k] = random_normal(seed, id, RandomPurpose::InitialVelocity, 0);
    p.vy[k] = random_normal(seed, id, RandomPurpose::InitialVelocity, 1);
    p.vz[k] = random_normal(seed, id, RandomPurpose::InitialVelocity, 2);
    px += p.mass[k] * p.vx[k];
    py += p.mass[k] * p.vy[k];
    pz += p.mass[k] * p.vz[k];
    m += p.mass[k];
  }
  double sum_sq = 0;
  for (std::size_t k = 0; k < n; ++k) {
    p.vx[k] -= px / m;
    p.vy[k] -= py / m;
    p.vz[k] -= pz / m;
    sum_sq += p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k];
  }
  const double rms = std::sqrt(sum_sq / static_cast<double>(n));
  const double scale = rms > 0.0 ? config_.disorder.speed / rms : 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    p.vx[k] *= scale;
    p.vy[k] *= scale;
    p.vz[k] *= scale;
  }
}

void Simulation::replace_history(const std::vector<std::uint64_t>& keys, const ContactTable& rows) {
  history_ = rows;
  history_keys_ = keys;
  history_keyed_apart_ = true;
}

bool Simulation::neighbors_due(bool from_cells, double skin) const {
  // The pair list is filtered from the neighbour list (a wider skin, found with cells), which is
  // rebuilt first when what is left of its skin no longer covers the pair list's: every pair
  // outside it is still farther apart than skin_left(), so the filtered list misses none.
  return from_cells || neighbors_.builds() == 0 || neighbors_.skin_left() * (1.0 - 1e-9) < skin;
}

Simulation::ListScales Simulation::list_scales() const {
  const double r_max = *std::max_element(particles_.radius.begin(), particles_.radius.end());
  const double speed = largest_speed();  // the largest is the same in any order
  return {r_max, speed, pair_skin(r_max, speed)};
}

void Simulation::rebuild_pairs(bool from_cells, const ListScales& scales, bool results_follow) {
  old_keys_.assign(pairs_.keys().begin(), pairs_.keys().end());
  old_by_key_.assign(pairs_.by_key().begin(), pairs_.by_key().end());
  const auto [r_max, speed, skin] = scales;
  const double box = config_.system.box_length;
  if (neighbors_due(from_cells, skin)) {
    // Locality: particles re-ordered by cell, so that the partners of a pair and the pairs of a
    // particle are close in memory; or, for the owner split, kept in id order. Ids, history and
    // results follow by key.
    if (keeps_id_order()) {
      // The owner split needs memory index = id (choose_owner_split); pairs sorted by key then
      // run in memory order too, and ids, set on the lattice, stay close in space.
      if (!in_id_order()) {
        const std::vector<std::size_t> by_id = particles_.index_by_id();
        particles_.permute(std::vector<std::int32_t>(by_id.begin(), by_id.end()));
        ++reorders_;
      }
    } else if (steps_ >= next_reorder_step_) {
      CellList cells;
      cells.build(particles_.x.data(), particles_.y.data(), particles_.z.data(), particles_.size(), box,
                  2.0 * r_max * (1.0 + config_.neighbor.skin));
      particles_.permute(cells.order());
      next_reorder_step_ = steps_ + kReorderInterval;
      ++reorders_;
    }
    neighbors_.build(particles_, box, build_skin(r_max, speed));
  }
  pairs_.filter(neighbors_, particles_, box, std::min(skin, neighbors_.skin()));
  // The pairs that touched in the last step go in front: contacts last, so until the next
  // filter the kernel finds most of them side by side, in full batches, instead of spread
  // among the candidates apart (a loose packing has three candidates for each contact). Where
  // nearly every candidate touches, the key order is as good and the sum needs no merge.
  // One walk of the old and new keys finds each new pair's old row, which the front and both
  // tables then take (three merges, each with its own walk, had been 2.3% of a dense step); the
  // filtered pairs are in key order here.
  const KeyedRows old_rows{old_keys_, old_by_key_};
  old_row_of_each(old_rows, pairs_.rows(), old_row_);
  choose_owner_split();
  if (contacts_first_) {
    front_.resize(pairs_.size());
    std::size_t touching = 0;
    for (std::size_t b = 0; b < old_row_.size(); ++b) {
      front_[b] = old_row_[b] >= 0 ? results_.flags[static_cast<std::size_t>(old_row_[b])] & kernels::kTouching : 0;
      touching += front_[b];
    }
    if (static_cast<double>(touching) < kContactsFirstBelow * static_cast<double>(pairs_.size())) {
      pairs_.arrange(front_, part_boundary());
      // Slot q now holds the pair of key place key_rank()[q].
      const std::vector<std::int32_t>& rank = pairs_.key_rank();
      arranged_old_row_.resize(old_row_.size());
      for (std::size_t q = 0; q < rank.size(); ++q) arranged_old_row_[q] = old_row_[static_cast<std::size_t>(rank[q])];
      std::swap(old_row_, arranged_old_row_);
    }
  }
  // Into the spare tables, whose storage is kept: the pair list is filtered every ~50 steps.
  if (history_keyed_apart_) {
    const std::vector<std::int32_t> in_key_order;
    spare_history_.merge_from(history_, KeyedRows{history_keys_, in_key_order}, pairs_.rows());
  } else {
    spare_history_.carry_from(history_, old_row_);
  }
  // The results of the step's contact loop replace them all (docs/benchmarks.md,
  // "Twenty-seventh session": carrying them had been 0.9% of a dense step).
  if (results_follow) spare_results_.carry_flags_from(results_, old_row_);
  else spare_results_.carry_from(results_, old_row_);
  std::swap(history_, spare_history_);
  std::swap(results_, spare_results_);
  if (history_keyed_apart_) forget_zeroed_pairs();  // the rows came from elsewhere
  history_keys_.clear();
  history_keyed_apart_ = false;
  owner_lists();
}

bool Simulation::keeps_id_order() const { return threads_ >= 2 && pairs_.size() < split_pairs_; }

bool Simulation::owner_wanted() const {
  return keeps_id_order() && owner_mode_ != OwnerSplit::Never && rows_possible() && particles_.size() >= 16;
}

bool Simulation::in_id_order() const {
  for (std::size_t k = 0; k < particles_.size(); ++k)
    if (particles_.id[k] != static_cast<std::int32_t>(k)) return false;
  return true;
}

void Simulation::choose_owner_split() {
  const std::size_t n = particles_.size(), m = pairs_.size();
  // Which mode the next interval between rebuilds takes, by the measured step times of both.
  const bool wanted = owner_wanted() && in_id_order();
  if (split_measured_) split_chooser_.note(owner_active_, split_steps_, split_cycles_);
  split_steps_ = split_cycles_ = 0;
  split_settling_ = SplitChooser::kSettlingSteps;
  split_measured_ = wanted;
  owner_active_ = wanted && (owner_mode_ == OwnerSplit::Always || split_chooser_.choose());
  owner_particles_ = n, owner_boundary_ = m;
  if (!owner_active_) return;
  // A step's work by first particle, in units of one particle's first half: a pair that touched
  // in the last step costs the law and its sum (about six), one apart its listing. The pairs
  // are in key order here, and a first particle's index is its id.
  constexpr double kTouchingCost = 6.0, kApartCost = 0.5;
  std::vector<double>& work = owner_work_by_particle_;
  work.assign(n, 1.0);
  const std::int32_t* first = pairs_.first().data();
  double total = static_cast<double>(n);
  for (std::size_t b = 0; b < m; ++b) {
    const bool touched = old_row_[b] >= 0 && (results_.flags[static_cast<std::size_t>(old_row_[b])] & kernels::kTouching);
    const double w = touched ? kTouchingCost : kApartCost;
    work[static_cast<std::size_t>(first[b])] += w;
    total += w;
  }
  // Thread 0's share of the estimated work: where the threads took unequal time for their
  // estimates since the last choice (the two cores of a shared machine need not be equally fast,
  // and thread 1 pays for what crosses between them), the share moves halfway to what would have
  // evened them out. Only the split follows the clock; no result depends on it.
  if (fixed_share_ > 0.0) owner_share_ = fixed_share_;
  else if (owner_work_[0] > 0.0 && owner_work_[1] > 0.0 && owner_busy_[0].cycles > 0 && owner_busy_[1].cycles > 0) {
    const double c0 = static_cast<double>(owner_busy_[0].cycles) / owner_work_[0];
    const double c1 = static_cast<double>(owner_busy_[1].cycles) / owner_work_[1];
    owner_share_ = std::clamp(0.5 * owner_share_ + 0.5 * c1 / (c0 + c1), 0.2, 0.8);
  }
  std::size_t h = 0;
  for (double left = 0.0; h < n && left + work[h] <= owner_share_ * total; ++h) left += work[h];
  h = std::clamp<std::size_t>(8 * ((h + 4) / 8), 8, n - 8);  // whole blocks of the first half's pairs
  owner_particles_ = h;
  owner_work_[0] = std::accumulate(work.begin(), work.begin() + static_cast<std::ptrdiff_t>(h), 0.0);
  owner_work_[1] = total - owner_work_[0];
  owner_busy_[0].cycles = owner_busy_[1].cycles = 0;
  owner_boundary_ = static_cast<std::size_t>(std::lower_bound(first, first + m, static_cast<std::int32_t>(h)) - first);
}

void Simulation::owner_lists() {
  owner_second_.clear();
  owner_cross_.clear();
  if (!owner_active_) return;
  const std::size_t n = particles_.size(), h = owner_particles_;
  const std::int32_t* second = pairs_.second().data();
  // The first part's pairs are stored in slots [0, owner_boundary_) (PairList::arrange).
  owner_second_.assign(second, second + pairs_.size());
  for (std::size_t q = 0; q < owner_boundary_; ++q)
    if (static_cast<std::size_t>(second[q]) >= h) owner_second_[q] = static_cast<std::int32_t>(n);
  const KeyedRows rows = pairs_.rows();
  for (std::size_t k = 0; k < owner_boundary_; ++k) {
    const std::size_t q = rows.row(k);
    if (static_cast<std::size_t>(second[q]) >= h) owner_cross_.push_back(static_cast<std::int32_t>(q));
  }
}

void Simulation::refresh_split() {
  const bool want = owner_wanted();
  if (want && !in_id_order()) rebuild_pairs(true);  // re-orders the particles by id
  else if (want != owner_active_ || !pairs_.arranged_for(part_boundary())) rebuild_pairs(false);
}

void Simulation::set_threads(int threads) {
  threads_ = threads < 1 ? 1 : threads;
  refresh_split();
}

void Simulation::set_owner_split(OwnerSplit mode, double share) {
  owner_mode_ = mode;
  fixed_share_ = share > 0.0 && share < 1.0 ? share : 0.0;
  if (owner_wanted()) rebuild_pairs(!in_id_order());  // the split chosen anew
  else refresh_split();
}

void Simulation::set_particle_rows(bool on) {
  particle_rows_ = on;
  refresh_split();
}

void Simulation::set_kernel(KernelKind kernel) {
  kernel_ = kernel;
  refresh_split();
}

void Simulation::forget_zeroed_pairs() {
  for (auto& f : results_.flags) f = static_cast<std::uint8_t>(f & ~kernels::kApartZeroed);
}

double Simulation::largest_speed() const {
  const Particles& p = particles_;
  double v2 = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) v2 = std::max(v2, p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k]);
  return std::sqrt(v2);
}

double Simulation::build_skin(double r_max, double speed) const {
  // The configured skin, widened while the particles are fast so that the list lasts about
  // kListSteps steps: at the start (u_mix = 0.1) a skin of 0.1 radii lasts ~16 steps and a
  // rebuild costs ~10 steps. Capped at one radius. A function of the state only, and the
  // trajectory does not depend on the skin, so results stay deterministic and unchanged.
  const double wide = 2.0 * static_cast<double>(kListSteps) * speed * next_dt();
  return std::max(config_.neighbor.skin * r_max, std::min(wide, r_max));
}

double Simulation::pair_skin(double r_max, double speed) const {
  // What the pairs can close in kPairListSteps steps at the current largest speed and growth
  // rate. Many candidates of a loose packing are within a thousandth of a radius of touching,
  // and each costs the kernel its positions and an apart test, or a lane of the law, every
  // step; a filter costs a distance test per neighbour and the merges. A floor keeps a still
  // packing from filtering every step (docs/benchmarks.md, "Sixth session").
  const double dt = next_dt();
  const double growth = phase_ == Phase::Growth ? std::expm1(config_.growth.rate * dt) : 0.0;
  const double per_step = 2.0 * (speed * dt + r_max * growth);
  return std::max(static_cast<double>(kPairListSteps) * per_step, 1e-2 * config_.neighbor.skin * r_max);
}

bool Simulation::damping_on() const {
  return phase_ == Phase::Mixing ? config_.disorder.damping : true;
}

namespace {
using particle_rows::FirstHalf;
using particle_rows::grown_mass;
#if defined(__AVX2__)
using particle_rows::rows_first_half;
using particle_rows::rows_ordered_sum;
using particle_rows::rows_ordered_sum_stored;
using particle_rows::rows_kick;
using particle_rows::rows_resync_inverses;
#endif

// Where a part of the pairs adds its forces and torques: F and q themselves, or a scratch set.
struct ForceSums {
  double* __restrict fx;
  double* __restrict fy;
  double* __restrict fz;
  double* __restrict tx;
  double* __restrict ty;
  double* __restrict tz;
};

ForceSums force_sums_of(Particles& p) {
  return {p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data()};
}

// Raw views of the particle arrays for the integrator loops (F and q from ForceSums): restrict
// tells the compiler the arrays do not overlap, so the loops vectorize without run-time alias checks.
struct Kinematics : ForceSums {
  double* __restrict x;
  double* __restrict y;
  double* __restrict z;
  double* __restrict vx;
  double* __restrict vy;
  double* __restrict vz;
  double* __restrict wx;
  double* __restrict wy;
  double* __restrict wz;
  double* __restrict radius;
  double* __restrict mass;
  double* __restrict inv_mass;
  double* __restrict inv_inertia;
  explicit Kinematics(Particles& p)
      : ForceSums(force_sums_of(p)), x(p.x.data()), y(p.y.data()), z(p.z.data()), vx(p.vx.data()),
        vy(p.vy.data()), vz(p.vz.data()), wx(p.wx.data()), wy(p.wy.data()), wz(p.wz.data()),
        radius(p.radius.data()), mass(p.mass.data()), inv_mass(p.inv_mass.data()), inv_inertia(p.inv_inertia.data()) {}
};

// B1, B2: the background damping of particle i starts its force and torque sums.
inline void background_damping(const Kinematics& k, std::size_t i, double vx, double vy, double vz, double wx,
                               double wy, double wz, double r, double gamma_b, double gamma_br) {
  k.fx[i] = -gamma_b * vx;
  k.fy[i] = -gamma_b * vy;
  k.fz[i] = -gamma_b * vz;
  const double c = -gamma_br * r * r;
  k.tx[i] = c * wx;
  k.ty[i] = c * wy;
  k.tz[i] = c * wz;
}

// I1 first half: half kick, drift, growth (G3) and B1/B2 at the half-step velocity as the start
// of the force sum. Mass from the new radius as Particles::set_radius computes it; the inverse
// mass and inertia are scaled by the common factors factor^-3 and factor^-5 instead of divided
// per particle (two divisions per particle were a fifth of a dilute step); Particles'
// resync_inverses() recomputes them exactly every kResyncInterval steps (a fixed schedule, so
// that re-ordering or an extra rebuild leaves the trajectory bitwise the same), so the scaled
// values never drift from 1/m by more than the rounding of a few hundred products.
// With Owed, the previous step's second half kick (half time step `owed`, the same forces and
// inverses) comes first, rounded as finish_particles rounds it: the two kicks in one pass.
template <bool Grow, bool Owed>
FirstHalf kick_drift_grow(Kinematics k, std::size_t begin, std::size_t end, double owed, double half, double dt,
                          double factor, double density, double gamma_b, double gamma_br) {
  const double f2 = factor * factor;
  const double inv3 = 1.0 / (f2 * factor), inv5 = inv3 / f2;
  double max_vx_sq = 0.0, max_vy_sq = 0.0, max_vz_sq = 0.0;
  double check = 0.0, position_check = 0.0;
#pragma omp simd reduction(max : max_vx_sq, max_vy_sq, max_vz_sq) reduction(+ : check, position_check)
  for (std::size_t i = begin; i < end; ++i) {
    double ux = k.vx[i], uy = k.vy[i], uz = k.vz[i], ox = k.wx[i], oy = k.wy[i], oz = k.wz[i];
    if constexpr (Owed) {
      ux += k.fx[i] * k.inv_mass[i] * owed;
      uy += k.fy[i] * k.inv_mass[i] * owed;
      uz += k.fz[i] * k.inv_mass[i] * owed;
      ox += k.tx[i] * k.inv_inertia[i] * owed;
      oy += k.ty[i] * k.inv_inertia[i] * owed;
      oz += k.tz[i] * k.inv_inertia[i] * owed;
      check += ux + uy + uz + ox + oy + oz;
    }
    const double vx = ux + k.fx[i] * k.inv_mass[i] * half;
    const double vy = uy + k.fy[i] * k.inv_mass[i] * half;
    const double vz = uz + k.fz[i] * k.inv_mass[i] * half;
    const double wx = ox + k.tx[i] * k.inv_inertia[i] * half;
    const double wy = oy + k.ty[i] * k.inv_inertia[i] * half;
    const double wz = oz + k.tz[i] * k.inv_inertia[i] * half;
    k.vx[i] = vx, k.vy[i] = vy, k.vz[i] = vz;
    k.wx[i] = wx, k.wy[i] = wy, k.wz[i] = wz;
    const double x = k.x[i] + vx * dt, y = k.y[i] + vy * dt, z = k.z[i] + vz * dt;
    k.x[i] = x, k.y[i] = y, k.z[i] = z;
    position_check += x + y + z;
    double r = k.radius[i];
    if constexpr (Grow) {
      r = r * factor;
      k.radius[i] = r;
      k.mass[i] = grown_mass(density, r);
      k.inv_mass[i] *= inv3;
      k.inv_inertia[i] *= inv5;
    }
    background_damping(k, i, vx, vy, vz, wx, wy, wz, r, gamma_b, gamma_br);
    max_vx_sq = std::max(max_vx_sq, vx * vx);
    max_vy_sq = std::max(max_vy_sq, vy * vy);
    max_vz_sq = std::max(max_vz_sq, vz * vz);
  }
  return {{max_vx_sq, max_vy_sq, max_vz_sq}, check, position_check};
}

// The end of a step for particles [begin, end): with AddSums the second part's sums are added
// to the first part's in F and q (and reset to zero for the next step); with Kick the I1 second
// half kick follows. Returns a sum that is finite iff every velocity is (0 without Kick).
template <bool AddSums, bool Kick>
double finish_particles(Kinematics k, const ForceSums& s, std::size_t begin, std::size_t end, double half) {
  double check = 0.0;
#pragma omp simd reduction(+ : check)
  for (std::size_t i = begin; i < end; ++i) {
    if constexpr (AddSums) {
      k.fx[i] += s.fx[i], k.fy[i] += s.fy[i], k.fz[i] += s.fz[i];
      k.tx[i] += s.tx[i], k.ty[i] += s.ty[i], k.tz[i] += s.tz[i];
      s.fx[i] = 0.0, s.fy[i] = 0.0, s.fz[i] = 0.0, s.tx[i] = 0.0, s.ty[i] = 0.0, s.tz[i] = 0.0;
    }
    if constexpr (Kick) {
      k.vx[i] += k.fx[i] * k.inv_mass[i] * half;
      k.vy[i] += k.fy[i] * k.inv_mass[i] * half;
      k.vz[i] += k.fz[i] * k.inv_mass[i] * half;
      k.wx[i] += k.tx[i] * k.inv_inertia[i] * half;
      k.wy[i] += k.ty[i] * k.inv_inertia[i] * half;
      k.wz[i] += k.tz[i] * k.inv_inertia[i] * half;
      check += k.vx[i] + k.vy[i] + k.vz[i] + k.wx[i] + k.wy[i] + k.wz[i];
    }
  }
  return check;
}

// The ordered sum of the per-pair results of the pairs in `list` (pair order) into F and q: it
// does not depend on how the pairs were computed. Pairs are sorted by (id_i, id_j), so a
// particle's pairs as the second particle all come before its own run of pairs as the first:
// each pair's terms of its second particle (minus the force, its torque tj) are added at once,
// and the terms of a run's first particle (the force, ti) in registers, added where the run
// ends. Every particle so gets its second-particle terms in pair order, then its run's sum (the
// order rows_ordered_sum keeps too). One pass reads each pair's nine results from its block
// once; two passes over six fields each, the form of the twenty arrays, took 2.6 times as long
// on the blocks at N = 110,592 (docs/benchmarks.md, "Thirtieth session").
void add_particle_sums(const std::int32_t* __restrict pi, const std::int32_t* __restrict pj,
                       const double* __restrict results, const std::int32_t* __restrict list, std::size_t count,
                       const ForceSums& k) {
  std::size_t t = 0;
  while (t < count) {
    const auto i = pi[list[t]];
    double sx = 0, sy = 0, sz = 0, ux = 0, uy = 0, uz = 0;
    for (; t < count && pi[list[t]] == i; ++t) {
      const auto q = static_cast<std::size_t>(list[t]);
      const double* r = results + kernels::blocked_slot(q);
      auto field = [r](std::size_t f) { return r[kernels::field_offset(f)]; };
      const double fx = field(kernels::kFx), fy = field(kernels::kFy), fz = field(kernels::kFz);
      const auto j = static_cast<std::size_t>(pj[q]);
      k.fx[j] -= fx, k.fy[j] -= fy, k.fz[j] -= fz;
      k.tx[j] += field(kernels::kTjx), k.ty[j] += field(kernels::kTjy), k.tz[j] += field(kernels::kTjz);
      sx += fx, sy += fy, sz += fz;
      ux += field(kernels::kTix), uy += field(kernels::kTiy), uz += field(kernels::kTiz);
    }
    const auto u = static_cast<std::size_t>(i);
    k.fx[u] += sx, k.fy[u] += sy, k.fz[u] += sz;
    k.tx[u] += ux, k.ty[u] += uy, k.tz[u] += uz;
  }
}

// The second part's sums, six arrays of n in one buffer.
ForceSums scratch_sums(aligned_vector<double>& buffer, std::size_t n) {
  double* s = buffer.data();
  return {s, s + n, s + 2 * n, s + 3 * n, s + 4 * n, s + 5 * n};
}

// Particles per chunk of the first half step: 19 arrays of 256 doubles, 39 kB, within L1 (48 kB).
constexpr std::size_t kKickChunk = 256;

// Thread t's share of n particles: boundaries at multiples of 8, so vector loops see whole blocks.
std::pair<std::size_t, std::size_t> share(std::size_t n, int t, int threads) {
  const std::size_t blocks = (n + 7) / 8, tt = static_cast<std::size_t>(t), tn = static_cast<std::size_t>(threads);
  return {std::min(n, 8 * (blocks * tt / tn)), std::min(n, 8 * (blocks * (tt + 1) / tn))};
}

// The owner split's clock (Simulation::owner_busy_), which exists only where it does.
std::uint64_t cycle_stamp() {
#if defined(__AVX2__)
  return __rdtsc();
#else
  return 0;
#endif
}

// The overlap limit test on both parts' largest overlaps, false for a NaN (which std::max could drop).
bool within_limit(const double (&largest)[2], double limit) { return largest[0] <= limit && largest[1] <= limit; }

// Largest overlap of pairs [begin, end): four vectors of running maxima (a `reduction(max)` of
// std::max compiled to masked gathers, a tenth of a loose step; eight doubles in an array stayed
// scalar, a compare and a blend per pair; one vector's chain of compares and selects was no
// faster than that, docs/benchmarks.md, "Twenty-fifth session"). A NaN survives only as the last
// value of its lane, so the limit test can pass with one; such a pair (a non-finite position)
// does not touch, and check_overlaps() skips it too.
double largest_overlap(const double* __restrict overlap, std::size_t begin, std::size_t end) {
  using B = xsimd::batch<double>;
  constexpr std::size_t W = B::size, R = 4;  // four independent chains of compare and select
  B lanes[R] = {B(0.0), B(0.0), B(0.0), B(0.0)};
  std::size_t q = begin;
  for (; q + R * W <= end; q += R * W)
    for (std::size_t r = 0; r < R; ++r) {
      const B v = B::load_unaligned(overlap + q + r * W);
      lanes[r] = xsimd::select(!(v <= lanes[r]), v, lanes[r]);
    }
  alignas(64) double lane[R * W];
  for (std::size_t r = 0; r < R; ++r) lanes[r].store_aligned(lane + r * W);
  for (; q < end; ++q) lane[0] = !(overlap[q] <= lane[0]) ? overlap[q] : lane[0];
  double largest = 0.0;
  for (double v : lane) largest = !(v <= largest) ? v : largest;
  return largest;
}
}  // namespace

void Simulation::compute_forces(double dt) {
  const double gb = damping_on() ? config_.damping.background : 0.0;
  const double gbr = damping_on() ? config_.damping.background_rotational : 0.0;
  const Kinematics k(particles_);
  for (std::size_t i = 0; i < particles_.size(); ++i)
    background_damping(k, i, k.vx[i], k.vy[i], k.vz[i], k.wx[i], k.wy[i], k.wz[i], k.radius[i], gb, gbr);
  add_contact_forces(dt);
}

void Simulation::set_split_pairs(std::size_t min_pairs) {
  split_pairs_ = min_pairs;
  refresh_split();
}

std::size_t Simulation::part_boundary() const {
  if (owner_active_) return owner_boundary_;
  const std::size_t m = pairs_.size();
  return m < split_pairs_ ? m : std::min(m, 8 * ((m + 15) / 16));  // half, at a batch boundary
}

void Simulation::prepare_parts() {
  const std::size_t m = pairs_.size(), n = particles_.size();
  for (auto* lists : {&touching_, &touching_by_key_})
    for (auto& list : *lists)
      if (list.size() < m + kernels::kTouchingListSlack) list.resize(m + kernels::kTouchingListSlack);
  if (sums_apart() && part_sums_.size() != 6 * n) part_sums_.assign(6 * n, 0.0);
  if (uses_packed_copy()) packed_.resize(kernels::kPackedStride * n);
}

bool Simulation::uses_packed_copy() const {
  // Packed in the first half step's chunks, from L1, a particle costs about a fifth of what a
  // pair saves over hardware gathers (bench_step, dilute states with 550 and 664 pairs for 1728
  // particles: 1.06x and 1.08x faster packed): it pays from about n/5 candidate pairs; the
  // engine packs from n/4.
  return kernel_ != KernelKind::Reference && 4 * pairs_.size() > particles_.size();
}

kernels::ParticleView Simulation::kernel_view() const {
  kernels::ParticleView view = particles_.view();
  if (uses_packed_copy()) view.packed = packed_.data();
  return view;
}

bool Simulation::rows_possible() const {
#if defined(__AVX2__)
  return particle_rows_ && kernel_ != KernelKind::Reference && uses_packed_copy();
#else
  return false;
#endif
}

bool Simulation::rows_apply() const { return rows_possible() && (part_boundary() == pairs_.size() || owner_active_); }

bool Simulation::sums_apart() const { return part_boundary() < pairs_.size() && !owner_active_; }

void Simulation::import_rows() {
  Particles& p = particles_;
  const std::size_t n = p.size();
  packed_.resize(kernels::kPackedStride * n);
  kernels::pack_particles(p.view(), n, packed_.data());
  force_rows_.assign(8 * (n + 1), 0.0);  // row n: the owner split's spare (owner_second_)
  for (std::size_t i = 0; i < n; ++i) {
    packed_[12 * i + 10] = p.inv_mass[i];
    packed_[12 * i + 11] = p.inv_inertia[i];
    double* f = force_rows_.data() + 8 * i;
    f[0] = p.fx[i], f[1] = p.fy[i], f[2] = p.fz[i], f[3] = p.tx[i], f[4] = p.ty[i], f[5] = p.tz[i];
  }
  rows_current_ = true;
  rows_grown_ = false;
}

namespace {
// Particle i's position, radius and velocity from its row [x y z a][vx vy vz wx][wy wz . .].
void positions_from_row(Particles& p, std::size_t i, const double* r) {
  p.x[i] = r[0], p.y[i] = r[1], p.z[i] = r[2], p.radius[i] = r[3];
  p.vx[i] = r[4], p.vy[i] = r[5], p.vz[i] = r[6];
}
}  // namespace

void Simulation::export_positions() {
  for (std::size_t i = 0; i < particles_.size(); ++i) positions_from_row(particles_, i, packed_.data() + 12 * i);
}

void Simulation::export_rows() {
  Particles& p = particles_;
  const double density = config_.system.density;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double* r = packed_.data() + 12 * i;
    positions_from_row(p, i, r);
    p.wx[i] = r[7], p.wy[i] = r[8], p.wz[i] = r[9];
    p.inv_mass[i] = r[10], p.inv_inertia[i] = r[11];
    if (rows_grown_) p.mass[i] = grown_mass(density, r[3]);
    const double* f = force_rows_.data() + 8 * i;
    p.fx[i] = f[0], p.fy[i] = f[1], p.fz[i] = f[2], p.tx[i] = f[3], p.ty[i] = f[4], p.tz[i] = f[5];
  }
  rows_current_ = false;
}

double Simulation::contact_part(double dt, int part, const kernels::ParticleView& particles) {
  const double largest = contact_kernel(dt, part, particles);
  contact_sum(part);
  return largest;
}

double Simulation::contact_kernel(double dt, int part, const kernels::ParticleView& particles) {
  const std::size_t m = pairs_.size(), boundary = part_boundary();
  const std::size_t begin = part == 0 ? 0 : boundary, end = part == 0 ? boundary : m;
  if (begin == end) return 0.0;
  const kernels::PairView pairs = pairs_.view();
  const kernels::HistoryView history = history_.view();
  const kernels::PairResultView results = results_.view();
  const double box = config_.system.box_length;
  if (kernel_ == KernelKind::Reference) {
    kernels::reference::contact_loop(particles, pairs, history, results, begin, end, box, config_.contact, dt);
  } else {
    const kernels::SimdArch arch = kernel_ == KernelKind::SimdAvx2     ? kernels::SimdArch::Avx2
                                   : kernel_ == KernelKind::SimdAvx512 ? kernels::SimdArch::Avx512
                                                                       : kernels::SimdArch::Best;
    kernels::contact_loop_simd(arch, particles, pairs, history, results, begin, end, box, config_.contact, dt);
  }
  return largest_overlap(results.overlap, begin, end);
}

void Simulation::contact_sum(int part) {
  Particles& p = particles_;
  const std::size_t m = pairs_.size(), boundary = part_boundary();
  const std::size_t begin = part == 0 ? 0 : boundary, end = part == 0 ? boundary : m;
  const kernels::PairResultView results = results_.view();
#if defined(__AVX2__)
  // The owner split's second part: first the terms the first part's pairs owe its rows.
  if (owner_active_ && rows_current_ && part == 1)
    particle_rows::rows_add_second_terms(pairs_.second().data(), results.fx, results.flags, kernels::kTouching,
                                         owner_cross_.data(), owner_cross_.size(), force_rows_.data());
#endif
  if (begin == end) return;
  // Pairs apart have zero results and are left out: most candidates of a loose packing do not touch.
  const auto p_index = static_cast<std::size_t>(part);
  std::int32_t* touching = touching_[p_index].data();
  // The sum walks the contacts in key order: the front's and the rest's, each in key order, merged.
  const std::size_t front_end = std::clamp(pairs_.front_end(part), begin, end);
#if defined(__AVX2__)
  const kernels::PairResultView& r = results;
  // Under the owner split the first part's pairs add nothing to the second part's rows here.
  const std::int32_t* second =
      owner_active_ && part == 0 && rows_current_ ? owner_second_.data() : pairs_.second().data();
  // Where nearly all of the front's pairs touch, the sum walks them as stored and merges the
  // touching pairs behind the front in as it goes. Either form gives the same bits; the share
  // only chooses the faster, and where it was high in the last step only the pairs behind the
  // front are listed.
  auto stored = [&](const std::int32_t* behind, std::size_t behind_count) {
    const std::size_t in_front = rows_ordered_sum_stored(pairs_.first().data(), second, r.fx, r.flags,
                                                         kernels::kTouching, begin, front_end, behind, behind_count,
                                                         pairs_.key_rank().data(), force_rows_.data());
    sum_as_stored_[p_index] = 8 * in_front >= 7 * (front_end - begin);
  };
  if (rows_current_ && sum_as_stored_[p_index]) {
    stored(touching, kernels::list_touching(results.flags, front_end, end, touching));
    return;
  }
#endif
  const std::size_t count = kernels::list_touching(results.flags, begin, end, touching);
#if defined(__AVX2__)
  if (rows_current_) {
    const std::size_t in_front =
        static_cast<std::size_t>(std::lower_bound(touching, touching + count, front_end) - touching);
    if (8 * in_front >= 7 * (front_end - begin)) {
      stored(touching + in_front, count - in_front);
      return;
    }
  }
#endif
  const std::int32_t* list = touching;
  if (front_end < end)
    list = kernels::touching_in_key_order(list, count, static_cast<std::int32_t>(front_end), pairs_.key_rank().data(),
                                          touching_by_key_[p_index].data());
#if defined(__AVX2__)
  if (rows_current_) {
    rows_ordered_sum(pairs_.first().data(), second, r.fx, list, count, force_rows_.data());
    return;
  }
#endif
  // Under the owner split on the arrays (one thread: the forces of a state, compute_forces),
  // the second part follows the first into F and q, which is the key order of all pairs.
  const ForceSums sums = part == 0 || !sums_apart() ? force_sums_of(p) : scratch_sums(part_sums_, p.size());
  add_particle_sums(pairs_.first().data(), pairs_.second().data(), results.fx, list, count, sums);
}

void Simulation::add_contact_forces(double dt) {
  if (pairs_.size() == 0) return;
  prepare_parts();
  const kernels::ParticleView view = kernel_view();
  if (view.packed) kernels::pack_particles(view, particles_.size(), packed_.data());
  const double largest[2] = {contact_part(dt, 0, view), contact_part(dt, 1, view)};
  if (!within_limit(largest, config_.safety.max_overlap * min_radius_)) check_overlaps();
  if (sums_apart())
    finish_particles<true, false>(Kinematics(particles_), scratch_sums(part_sums_, particles_.size()), 0,
                                  particles_.size(), 0.0);
}

std::vector<std::int32_t> Simulation::touching_rows_in_key_order() const {
  std::vector<std::int32_t> touching;
  const KeyedRows rows = pairs_.rows();
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (results_.flags[rows.row(k)] & kernels::kTouching) touching.push_back(static_cast<std::int32_t>(rows.row(k)));
  return touching;
}

void Simulation::check_overlaps() const {
  // Called when the largest overlap exceeds limit * (smallest radius): only then is the
  // per-pair test against each pair's own smaller radius needed.
  const double limit = config_.safety.max_overlap;
  const double* overlap = results_.overlap.data();
  const Particles& p = particles_;
  for (const std::int32_t row : touching_rows_in_key_order()) {  // the message names the first such pair
    const auto q = static_cast<std::size_t>(row);
    const auto i = static_cast<std::size_t>(pairs_.first()[q]), j = static_cast<std::size_t>(pairs_.second()[q]);
    if (!(overlap[q] <= limit * std::min(p.radius[i], p.radius[j])))
      throw NumericalError(fmt::format(
          "step {}: overlap {:.6g} between particles {} and {} (radii {:.6g}, {:.6g}) exceeds safety.max_overlap = {:g} "
          "of the smaller radius; the time step may be too large or the particles too fast",
          steps_, overlap[q], p.id[i], p.id[j], p.radius[i], p.radius[j], limit));
  }
}

double Simulation::next_dt() const {
  if (config_.time.dt > 0.0) return config_.time.dt;
  return contact_duration(config_, min_radius_) / config_.time.steps_per_contact;  // D3
}

double Simulation::phase_time_left() const {
  switch (phase_) {
    case Phase::Mixing: return config_.disorder.duration - (time_ - phase_start_);
    case Phase::Growth:
      return std::max(0.0, std::log(config_.growth.target_volume_fraction / volume_fraction_) / (3.0 * config_.growth.rate));
    case Phase::Relaxation: return config_.relaxation.duration - (time_ - phase_start_);
    case Phase::Done: return 0.0;
  }
  return 0.0;
}

void Simulation::set_phase(Phase p) {
  phase_ = p;
  phase_start_ = time_;
}

void Simulation::advance_phase() {
  if (phase_ == Phase::Mixing) set_phase(Phase::Growth);
  else if (phase_ == Phase::Growth) set_phase(config_.relaxation.duration > 0.0 ? Phase::Relaxation : Phase::Done);
  else set_phase(Phase::Done);
}


void Simulation::step() {
  take_step(false);
  if (rows_current_) export_rows();
}

void Simulation::advance(std::int64_t max_steps, double until, const std::atomic<int>* stop) {
  const std::int64_t end = steps_ + std::max<std::int64_t>(max_steps, 1);
  try {
    while (phase_ != Phase::Done) {
      const Phase before = phase_;
      take_step(true);
      if (steps_ >= end || phase_ != before || time_ >= until || (stop && stop->load(std::memory_order_relaxed))) break;
    }
  } catch (...) {
    // A step that throws after its first half has applied the owed kick; one that throws
    // before it (prepare_parts failing to allocate) still owes it: the caller sees whole steps.
    if (kick_owed_) settle();
    if (rows_current_) export_rows();
    throw;
  }
  settle();
  if (rows_current_) export_rows();
}

void Simulation::settle() {
  if (!kick_owed_) return;
  kick_owed_ = false;
#if defined(__AVX2__)
  if (rows_current_) {
    if (!std::isfinite(rows_kick(packed_.data(), force_rows_.data(), 0, particles_.size(), owed_half_))) {
      export_rows();
      throw_non_finite();
    }
    return;
  }
#endif
  const Kinematics k(particles_);
  if (!std::isfinite(finish_particles<false, true>(k, ForceSums{}, 0, particles_.size(), owed_half_))) throw_non_finite();
}

void Simulation::check_particles() {
  if (!particles_unchecked_) return;
  if (const auto bad = particles_.first_bad_particle()) {
    const std::string what = bad->bad_id()
                                 ? fmt::format("ids must be 0..{}, each once", particles_.size() - 1)
                                 : fmt::format("{} = {} is not finite and positive", bad->property, bad->value);
    throw std::invalid_argument(fmt::format("particles set by the caller: particle {} (id {}): {}", bad->index,
                                            particles_.id[bad->index], what));
  }
  // The caller may have changed radii: D3 and the overlap check take the smallest.
  min_radius_ = particles_.smallest_radius();
  particles_unchecked_ = false;
}

void Simulation::throw_non_finite() const { throw_non_finite(steps_, time_); }

void Simulation::throw_non_finite(std::int64_t step, double time) const {
  const Particles& p = particles_;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double s = p.x[k] + p.y[k] + p.z[k] + p.vx[k] + p.vy[k] + p.vz[k] + p.wx[k] + p.wy[k] + p.wz[k];
    if (!std::isfinite(s))
      throw NumericalError(fmt::format("step {}: particle {} has a non-finite position or velocity (t = {:.9g})",
                                       step, p.id[k], time));
  }
  throw NumericalError(fmt::format("step {}: non-finite velocities (t = {:.9g})", step, time));
}

void Simulation::take_step(bool defer_kick) {
  if (phase_ == Phase::Done) return;
  const std::uint64_t step_start = threads_ >= 2 ? cycle_stamp() : 0;  // for split_chooser_
  check_particles();
  double dt = next_dt();
  const double left = phase_time_left();
  const bool last = dt >= left;
  if (last) dt = left;
  dt_ = dt;
  if (last && rows_current_) export_rows();  // the last growth factor is taken from the radii
  // The previous step's second half kick, if owed, is fused into this step's first half; the
  // last step of a phase applies its own, so that the phase ends between whole steps.
  const bool owed = kick_owed_;
  const double owed_half = owed_half_;
  const bool defer = defer_kick && !last;
  Particles& p = particles_;
  const std::size_t n = p.size();
  const double half = 0.5 * dt;
  const double gb = damping_on() ? config_.damping.background : 0.0;
  const double gbr = damping_on() ? config_.damping.background_rotational : 0.0;
  const bool grow = phase_ == Phase::Growth;
  double factor = 1.0;
  if (grow) {
    // G3: a <- a exp(g_r dt). The last factor is taken from the actual radii, not the tracked
    // nu, so that the final radii give nu_max to round-off rather than to the accumulated error.
    const double nu_max = config_.growth.target_volume_fraction;
    factor = last ? std::cbrt(nu_max / actual_volume_fraction()) : std::exp(config_.growth.rate * dt);
    min_radius_ *= factor;
    volume_fraction_ = last ? nu_max : volume_fraction_ * factor * factor * factor;
  }
  const bool resync = grow && steps_ % kResyncInterval == 0;
  prepare_parts();
  {
    const bool rows = rows_apply();
    if (rows && !rows_current_) import_rows();
    if (!rows && rows_current_) export_rows();
  }
  if (rows_current_) {
    ++row_steps_;
    if (grow) rows_grown_ = true;
  }
  kick_owed_ = false;  // from here on the first half applies it
  const bool pack = uses_packed_copy();
  // Threads take whole parts of the pairs (part_boundary): each computes its part and sums it
  // into its own set (F and q, or part_sums_), then the sets are added per particle. The parts
  // depend on the pair count only, so results are bitwise the same for any thread count. One
  // part (a short pair list) runs on one thread: a fork, join and barrier cost about 6 us here.
  const int threads = part_boundary() < pairs_.size() ? std::min(threads_, kParts) : 1;
  FirstHalf first_of[kParts];
  double largest_of[kParts] = {0.0, 0.0}, check_of[kParts] = {0.0, 0.0};
  double owed_check = 0.0, position_check = 0.0;  // the first half's checks, as thread 0 combined them
  const PairList::Bounds bounds = pairs_.bounds();
  bool stale = false;  // the decisions of thread 0, which all threads make alike
  std::exception_ptr failure;
  double travel = 0.0;
  // The overlap check's smallest radius. Every radius grows by the same factor, and a rounded
  // product is monotone in its factors, so the smallest radius times the factor, rounded, is the
  // smallest of the grown radii, bit for bit: no scan of the radii is needed (check_particles
  // takes it from the radii after the caller's changes).
  const double smallest = min_radius_;
  // The end of the step for particles [begin, end): the second part's sums added first if
  // any, then the second half kick, unless it is deferred.
  auto second_half = [&](std::size_t begin, std::size_t end) {
#if defined(__AVX2__)
    if (rows_current_) return defer ? 0.0 : rows_kick(packed_.data(), force_rows_.data(), begin, end, half);
#endif
    const Kinematics k(p);
    const bool sums = sums_apart();
    if (defer) return sums ? finish_particles<true, false>(k, scratch_sums(part_sums_, n), begin, end, half) : 0.0;
    return sums ? finish_particles<true, true>(k, scratch_sums(part_sums_, n), begin, end, half)
                : finish_particles<false, true>(k, ForceSums{}, begin, end, half);
  };
  // The first half of particles [c, e), then their inverses resynchronised if due: on the rows
  // while they are current, else on the arrays, which are then packed for the kernel if it
  // reads them packed.
  auto first_half = [&](const Kinematics& k, std::size_t c, std::size_t e) {
    const double rho = config_.system.density;
#if defined(__AVX2__)
    if (rows_current_) {
      double* P = packed_.data();
      double* FR = force_rows_.data();
      const FirstHalf f =
          grow ? (owed ? rows_first_half<true, true>(P, FR, c, e, owed_half, half, dt, factor, gb, gbr)
                       : rows_first_half<true, false>(P, FR, c, e, owed_half, half, dt, factor, gb, gbr))
               : (owed ? rows_first_half<false, true>(P, FR, c, e, owed_half, half, dt, factor, gb, gbr)
                       : rows_first_half<false, false>(P, FR, c, e, owed_half, half, dt, factor, gb, gbr));
      if (resync) rows_resync_inverses(P, c, e, rho);
      return f;
    }
#endif
    const FirstHalf f =
        grow ? (owed ? kick_drift_grow<true, true>(k, c, e, owed_half, half, dt, factor, rho, gb, gbr)
                     : kick_drift_grow<true, false>(k, c, e, owed_half, half, dt, factor, rho, gb, gbr))
             : (owed ? kick_drift_grow<false, true>(k, c, e, owed_half, half, dt, factor, rho, gb, gbr)
                     : kick_drift_grow<false, false>(k, c, e, owed_half, half, dt, factor, rho, gb, gbr));
    if (resync) p.resync_inverses(c, e);
    if (pack) kernels::pack_particles(p.view(), c, e, packed_.data());
    return f;
  };
  // The owner split gives each thread its own particles' rows (choose_owner_split).
  const bool owners = owner_active_ && threads > 1;
  auto body = [&](int t, int count) {
    const auto [begin, end] = owners ? (t == 0 ? std::pair<std::size_t, std::size_t>{0, owner_particles_}
                                                : std::pair<std::size_t, std::size_t>{owner_particles_, n})
                                     : share(n, t, count);
    const Kinematics before(p);  // a rebuild re-orders (and so re-allocates) the arrays
    // In chunks that fit L1 together, so that the packing reads what the kick just wrote.
    FirstHalf mine;
    std::uint64_t stamp = owners ? cycle_stamp() : 0, busy = 0;
    for (std::size_t c = begin; c < end; c += kKickChunk)
      mine.add(first_half(before, c, std::min(end, c + kKickChunk)));
    first_of[t] = mine;
    if (owners) busy += cycle_stamp() - stamp;
#pragma omp barrier
    // Every thread combines the same partial results in the same order and so decides alike.
    FirstHalf all;
    for (int u = 0; u < count; ++u) all.add(first_of[u]);
    const double my_owed = all.owed_check, my_positions = all.position_check;
    if (t == 0) owed_check = my_owed, position_check = my_positions;
    // A non-finite velocity of the owed kick ends the previous step's run before any kernel
    // sees a position moved by it, as the check at the end of that step would have. A
    // non-finite position ends this step: its pairs would read as apart (a NaN overlap is not
    // > 0), so no force or velocity would ever show it.
    if (!std::isfinite(my_owed) || !std::isfinite(my_positions)) return;
    const double my_travel = std::sqrt(all.speed_sq_bound()) * dt;
    const bool my_stale = bounds.stale_after(my_travel, factor);
    if (t == 0) travel = my_travel, stale = my_stale;
    if (my_stale) {
#pragma omp single
      {
        try {
          neighbors_.note_step(my_travel, factor);
          // A filter alone (most rebuilds: the neighbour list lasts ~20 of them) re-orders no
          // particle and reads only positions, radii and velocities, so the rows stay as they
          // are; exporting and importing all of them cost 0.7% of a run.
          if (rows_current_) export_positions();
          const ListScales scales = list_scales();
          const bool keep_rows = rows_current_ && !neighbors_due(false, scales.skin);
          if (rows_current_ && !keep_rows) export_rows();  // the same positions, radii and speeds
          rebuild_pairs(false, scales, true);  // this step's contact loop follows
          prepare_parts();
          if (keep_rows && !rows_apply()) export_rows();
          if (!rows_current_) {  // else the rows, unchanged, are still the particles' newest copy
            if (rows_apply()) import_rows();
            else if (uses_packed_copy()) kernels::pack_particles(p.view(), n, packed_.data());
          }
        } catch (...) {
          failure = std::current_exception();
        }
      }
      if (failure) return;
    }
    const kernels::ParticleView view = kernel_view();
    if (owners) stamp = cycle_stamp();
    for (int part = t; part < kParts; part += count) largest_of[part] = contact_kernel(dt, part, view);
    if (owners) busy += cycle_stamp() - stamp;
    if (owner_active_ && count > 1) {
#pragma omp barrier
    }
    if (owners) stamp = cycle_stamp();
    for (int part = t; part < kParts; part += count) contact_sum(part);
    if (owners) owner_busy_[t].cycles += busy + (cycle_stamp() - stamp);
    if (owners && t == 0) ++owner_steps_;
    // The rows' deferred second half has nothing to do: the join is the step's last barrier.
    if (defer && rows_current_) return;
#pragma omp barrier
    if (!within_limit(largest_of, config_.safety.max_overlap * smallest)) return;  // check_overlaps() below decides
    check_of[t] = second_half(begin, end);
  };
  if (threads > 1) {
#pragma omp parallel num_threads(threads)
    body(omp_get_thread_num(), omp_get_num_threads());
  } else {
    body(0, 1);
  }
  if (rows_current_ && (!std::isfinite(owed_check) || !std::isfinite(position_check) || failure ||
                        !within_limit(largest_of, config_.safety.max_overlap * smallest)))
    export_rows();
  if (!std::isfinite(owed_check)) throw_non_finite();
  if (!std::isfinite(position_check)) throw_non_finite(steps_ + 1, time_ + dt);
  if (failure) std::rethrow_exception(failure);
  if (!stale) {
    pairs_.note_step(travel, factor);
    neighbors_.note_step(travel, factor);
  }
  if (!within_limit(largest_of, config_.safety.max_overlap * smallest)) {
    try {
      check_overlaps();  // throws, unless each pair is within its own smaller radius's limit
    } catch (...) {
      std::fill(part_sums_.begin(), part_sums_.end(), 0.0);  // zero between steps, as always
      throw;
    }
    std::fill(std::begin(check_of), std::end(check_of), 0.0);
    check_of[0] = second_half(0, n);
  }
  const double check = check_of[0] + check_of[1];
  time_ += dt;
  ++steps_;
  if (defer) kick_owed_ = true, owed_half_ = half;  // its check comes with the next first half
  if (!std::isfinite(check) && rows_current_) export_rows();
  if (!std::isfinite(check)) throw_non_finite();
  // The interval's first steps (this rebuild's, and those that move the particles' rows to the
  // core of the new mode) measure the change, not the mode.
  if (split_measured_ && split_settling_ > 0) --split_settling_;
  else if (split_measured_) split_cycles_ += cycle_stamp() - step_start, ++split_steps_;
  if (last) advance_phase();
}

double Simulation::actual_volume_fraction() const { return volume_fraction_in(particles_.index_by_id()); }

double Simulation::volume_fraction_in(const std::vector<std::size_t>& by_id) const {
  // In id order: the last growth factor is taken from this sum, and the particles' order in
  // memory depends on when the lists were rebuilt.
  double sum = 0.0;
  for (std::size_t k : by_id) sum += particles_.radius[k] * particles_.radius[k] * particles_.radius[k];
  return 4.0 / 3.0 * kPi * sum / std::pow(config_.system.box_length, 3);
}

void Simulation::adopt_state(double time, Phase phase) {
  check_particles();
  time_ = time;
  set_phase(phase);
  volume_fraction_ = actual_volume_fraction();
  min_radius_ = particles_.smallest_radius();
  next_reorder_step_ = steps_;  // a state from elsewhere has no locality yet
  rebuild_pairs(true);
  // Forces for the first half kick, from the stored state; the stored history must not be
  // advanced by this evaluation (a kernel call integrates and may cut the springs).
  const ContactTable stored = history_;
  compute_forces(0.0);
  history_ = stored;
}

void Simulation::refresh() {
  check_particles();
  rebuild_pairs(true);
  compute_forces(0.0);
}

void Simulation::reorder(const std::vector<std::int32_t>& order) {
  particles_.permute(order);
  next_reorder_step_ = steps_ + kReorderInterval;  // the caller's order, not the cells'
  rebuild_pairs(true);
}

Sample Simulation::sample() const {
  const Particles& p = particles_;
  const std::size_t n = p.size();
  const double L = config_.system.box_length;
  const double volume = L * L * L;
  Sample s;
  s.time = time_;
  s.step = steps_;
  s.phase = phase_;
  s.dt = dt_ > 0.0 ? dt_ : next_dt();
  // Sums over the particles in id order, so that they do not depend on the memory order.
  const std::vector<std::size_t> by_id = p.index_by_id();
  double sum_r = 0, m_total = 0, mvx = 0, mvy = 0, mvz = 0;
  for (std::size_t k : by_id) {
    sum_r += p.radius[k];
    m_total += p.mass[k];
    mvx += p.mass[k] * p.vx[k];
    mvy += p.mass[k] * p.vy[k];
    mvz += p.mass[k] * p.vz[k];
  }
  s.radius = sum_r / static_cast<double>(n);
  s.volume_fraction = volume_fraction_in(by_id);
  s.void_ratio = 1.0 / s.volume_fraction - 1.0;
  const double mean_v[3] = {mvx / m_total, mvy / m_total, mvz / m_total};
  const double spacing = lattice_spacing();
  const auto side = config_.system.n_per_side;
  double disp_sq = 0;
  for (std::size_t k : by_id) {
    const double u[3] = {p.vx[k] - mean_v[0], p.vy[k] - mean_v[1], p.vz[k] - mean_v[2]};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) s.stress_kinetic[static_cast<std::size_t>(3 * a + b)] += p.mass[k] * u[a] * u[b];
    s.kinetic_energy += 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k]);
    s.rotational_energy += 0.5 / p.inv_inertia[k] * (p.wx[k] * p.wx[k] + p.wy[k] * p.wy[k] + p.wz[k] * p.wz[k]);
    const std::int64_t id = p.id[k];
    const double site[3] = {(static_cast<double>(id % side) + 0.5) * spacing,
                            (static_cast<double>((id / side) % side) + 0.5) * spacing,
                            (static_cast<double>(id / (side * side)) + 0.5) * spacing};
    const double d[3] = {p.x[k] - site[0], p.y[k] - site[1], p.z[k] - site[2]};
    disp_sq += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  }
  s.displacement_rms = std::sqrt(disp_sq / static_cast<double>(n)) / spacing;

  // Contacts: P1 static part, Z, Z*, overlap and branch statistics.
  // In key order, whatever the storage order: the sums' bits do not depend on it.
  const std::vector<std::int32_t> touching = touching_rows_in_key_order();
  auto results = const_cast<PairResults&>(results_).view();
  kernels::reference::stress_sum_listed(p.view(), pairs_.view(), results, touching.data(), touching.size(), L,
                                        s.stress_static.data());
  std::vector<std::int32_t> contacts_of(n, 0);
  const auto& pi = pairs_.first();
  const auto& pj = pairs_.second();
  double overlap_sum = 0;
  std::int64_t sliding = 0, rolling = 0, torsion = 0, adhesive = 0;
  for (const std::int32_t pair : touching) {
    const auto q = static_cast<std::size_t>(pair);
    const auto flags = results_.flags[q];
    const auto i = static_cast<std::size_t>(pi[q]), j = static_cast<std::size_t>(pj[q]);
    ++s.contacts;
    ++contacts_of[i];
    ++contacts_of[j];
    const double d_ij = 2.0 * p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
    const double rel = results_.overlap[q] / d_ij;
    overlap_sum += rel;
    s.overlap_max = std::max(s.overlap_max, rel);
    sliding += (flags & kernels::kSliding) ? 1 : 0;
    rolling += (flags & kernels::kRollingLimit) ? 1 : 0;
    torsion += (flags & kernels::kTorsionLimit) ? 1 : 0;
    adhesive += (flags & kernels::kAdhesive) ? 1 : 0;
  }
  // Z*: rattlers have fewer than 4 contacts (one pass, model.md section 4).
  std::int64_t contacts_between = 0;
  for (const std::int32_t pair : touching) {
    const auto q = static_cast<std::size_t>(pair);
    if (contacts_of[static_cast<std::size_t>(pi[q])] >= 4 && contacts_of[static_cast<std::size_t>(pj[q])] >= 4)
      ++contacts_between;
  }
  for (std::size_t k = 0; k < n; ++k) s.nonrattlers += contacts_of[k] >= 4 ? 1 : 0;
  s.coordination = 2.0 * static_cast<double>(s.contacts) / static_cast<double>(n);
  s.coordination_nonrattler =
      s.nonrattlers > 0 ? 2.0 * static_cast<double>(contacts_between) / static_cast<double>(s.nonrattlers) : 0.0;
  if (s.contacts > 0) {
    const double c = static_cast<double>(s.contacts);
    s.overlap_mean = overlap_sum / c;
    s.fraction_sliding = static_cast<double>(sliding) / c;
    s.fraction_rolling_limit = static_cast<double>(rolling) / c;
    s.fraction_torsion_limit = static_cast<double>(torsion) / c;
    s.fraction_adhesive = static_cast<double>(adhesive) / c;
  }
  for (std::size_t a = 0; a < 9; ++a) {
    s.stress_static[a] /= volume;
    s.stress_kinetic[a] /= volume;
    s.stress[a] = s.stress_static[a] + s.stress_kinetic[a];
  }
  s.pressure_static = (s.stress_static[0] + s.stress_static[4] + s.stress_static[8]) / 3.0;
  s.pressure_kinetic = (s.stress_kinetic[0] + s.stress_kinetic[4] + s.stress_kinetic[8]) / 3.0;
  s.pressure = s.pressure_static + s.pressure_kinetic;
  s.pressure_dimensionless = s.pressure * 2.0 * s.radius / config_.contact.normal.k1;  // P3
  return s;
}

}  // namespace swell

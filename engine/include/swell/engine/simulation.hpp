#pragma once
// The swelling run: owns the particles, pair list, contact history and the protocol G1-G5,
// and the order of a time step (I1). No global state: several can live in one process.
#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "swell/engine/config.hpp"
#include "swell/engine/contact_table.hpp"
#include "swell/engine/observables.hpp"
#include "swell/engine/pair_list.hpp"
#include "swell/engine/particles.hpp"
#include "swell/engine/split_chooser.hpp"

namespace swell {

// A numerical failure (NaN/Inf, overlap beyond the safe fraction). The message names the step
// and the particles.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// reference: the plain scalar oracle; simd: the template law on the widest batch compiled in;
// simd-avx2, simd-avx512: a fixed batch width (where compiled in).
enum class KernelKind { Reference, Simd, SimdAvx2, SimdAvx512 };
KernelKind parse_kernel_kind(const std::string& name);  // throws ConfigError
const char* kernel_name(KernelKind kind);

// Everything a Simulation holds besides its config, kernel and thread count: restoring it
// continues the run bitwise (checkpoint.hpp writes and reads it). The random generator is
// counter-based, keyed by (seed, id, purpose) and only used at the start, so the seed in the
// config is its whole state.
struct SimulationState {
  Particles particles;
  PairList::State pairs;
  PairList::State neighbors;
  ContactTable history;                    // parallel to pairs, or to history_keys when keyed apart
  PairResults results;                     // parallel to pairs
  std::vector<std::uint64_t> history_keys;  // keys of history rows while history_keyed_apart
  bool history_keyed_apart = false;
  std::int64_t next_reorder_step = 0, reorders = 0;
  Phase phase = Phase::Growth;
  double time = 0.0, phase_start = 0.0, dt = 0.0;
  double volume_fraction = 0.0, min_radius = 0.0;
  std::int64_t steps = 0;
};

class Simulation {
 public:
  explicit Simulation(Config config, KernelKind kernel = KernelKind::Simd);
  KernelKind kernel() const { return kernel_; }
  void set_kernel(KernelKind kernel);
  // OpenMP threads for a step. A step whose pairs are split in two parts (see set_split_pairs)
  // runs each part, and its share of the particle loops, on its own thread; results are bitwise
  // the same for any thread count. Below kSplitPairs pairs, two or more threads split the
  // particles between two threads by id (the owner split: each thread's first half step, law
  // and sums on its own particles' rows, in the same order as one thread's sum, so the same
  // bits), where the particles are kept in rows; the particles are then kept in id order. The
  // run measures the step times of the split and of one thread as it goes and keeps the faster
  // (split_chooser.hpp). Otherwise a step with one part runs on one thread.
  void set_threads(int threads);
  // For tests and benchmarks: whether two or more threads take the owner split where it applies
  // by the measured step times of both modes (Measured, the default: split_chooser.hpp), Always
  // or Never; and, with 0 < share < 1, thread 0's fixed share of the estimated work instead of
  // the measured balance. No result depends on either. owner_steps() counts the steps split so.
  enum class OwnerSplit { Measured, Always, Never };
  void set_owner_split(OwnerSplit mode, double share = 0.0);
  std::int64_t owner_steps() const { return owner_steps_; }
  // Pair lists of at least `min_pairs` pairs are split into two parts, each summed into its own
  // set of forces, the two sets added per particle. This changes the order of the force sums,
  // so results depend on it (round-off only); kSplitPairs is the default of every run. Each
  // part stores its contacts first on its own: pairs arranged for another split point are
  // filtered anew.
  void set_split_pairs(std::size_t min_pairs);
  // For tests and benchmarks: whether pair-list rebuilds store the pairs in contact first
  // (PairList::arrange; the default, where fewer than 95% of the candidates touch) or keep the
  // key order. No result depends on it.
  void set_contacts_first(bool on) { contacts_first_ = on; }
  // For tests and benchmarks: whether steps keep the particles in the kernel's packed rows
  // (packed.hpp) instead of in the arrays, so that a step does not copy them from the arrays
  // into the rows and sums the forces into one cache line a particle. It applies where the
  // kernel reads the rows (from n/4 candidate pairs, the SIMD kernels), on one part of the pairs,
  // in builds for AVX2 or better; it is on by default. The arithmetic is the same operation for
  // operation: no result depends on it. row_steps() counts the steps it applied to.
  void set_particle_rows(bool on);
  std::int64_t row_steps() const { return row_steps_; }
  static constexpr std::size_t kSplitPairs = 50000;
  int threads() const { return threads_; }

  const Config& config() const { return config_; }
  Phase phase() const { return phase_; }
  bool finished() const { return phase_ == Phase::Done; }
  double time() const { return time_; }
  std::int64_t step_count() const { return steps_; }
  double dt() const { return dt_; }           // of the last step taken
  double next_dt() const;                     // of the next step, before protocol shortening
  double volume_fraction() const { return volume_fraction_; }  // tracked: nu0 prod exp(3 g_r dt)
  double actual_volume_fraction() const;                        // from the current radii
  double phase_time_left() const;             // simulated time until the current phase ends

  // One velocity-Verlet step; the last step of a phase is shortened to end it exactly.
  void step();
  // Steps as step() does, bitwise, until after a step that makes max_steps steps, ends a phase,
  // reaches `until` (simulated time) or finds *stop non-zero. Between these steps each step's
  // second half kick is fused into the next step's first half, which reads the same forces
  // (one pass over the particles fewer); the last one is applied before it returns, so the
  // state is always between whole steps when the caller sees it. At least one step, unless done.
  void advance(std::int64_t max_steps, double until = std::numeric_limits<double>::infinity(),
               const std::atomic<int>* stop = nullptr);
  Sample sample() const;

  const Particles& particles() const { return particles_; }
  // The candidate pairs, their history and their last results, one row per pair in the pair
  // list's storage order: row q belongs to the pair with key pairs().keys()[q], and
  // pairs().find(key) gives a pair's row. (The storage order puts contacts first; every sum
  // and every output walks the pairs in key order.)
  const PairList& pairs() const { return pairs_; }
  const ContactTable& history() const { return history_; }
  const PairResults& pair_results() const { return results_; }
  // The rows of the pairs that touch in the last results, in key order: what the samples, the
  // contact output and the overlap check walk, so that none depends on the storage order.
  std::vector<std::int32_t> touching_rows_in_key_order() const;
  double lattice_spacing() const;
  std::int64_t pair_list_builds() const { return pairs_.builds(); }  // filtered from the neighbour list
  std::int64_t neighbor_list_builds() const { return neighbors_.builds(); }  // from cells
  std::int64_t reorders() const { return reorders_; }
  // Particles are re-ordered by cell at a neighbour-list build when at least this many steps
  // passed since the last re-ordering (builds come every ~100 steps early in a run).
  static constexpr std::int64_t kReorderInterval = 1000;
  // Steps between exact recomputations of the inverse masses, which growth steps scale.
  static constexpr std::int64_t kResyncInterval = 256;

  // For tests and embedding: replace the state and recompute forces (velocities are half-step
  // consistent only after the next step). What the step's own checks cannot see is checked once
  // before the next step, refresh() or adopt_state() after each call: radii, masses, inverse
  // masses and inertias finite and positive, ids 0..n-1 each once (std::invalid_argument, naming
  // the particle). Non-finite positions and velocities are the step's to find (NumericalError).
  // Call it again before each change: writes through a reference kept from an earlier call are
  // not checked again.
  Particles& mutable_particles() {
    particles_unchecked_ = true;
    return particles_;
  }
  ContactTable& mutable_history() {  // the caller may write any row: none is known zero any more
    forget_zeroed_pairs();
    return history_;
  }
  void set_phase(Phase p);
  void refresh();  // rebuild the pair list (keeping history) and recompute forces
  // After the particle arrays were replaced (e.g. read from a file): derive the tracked solid
  // fraction and smallest radius from the radii, set the clock, rebuild, and recompute forces
  // from the state (full-step velocities) without changing the history. Continuing from here is
  // close to, not bitwise equal to, continuing the run that wrote the state.
  void adopt_state(double time, Phase phase);
  // History rows for sorted pair keys; merged into the pair list at the next rebuild.
  void replace_history(const std::vector<std::uint64_t>& keys, const ContactTable& rows);
  // Re-order particles in memory (new[k] = old[order[k]]); ids and history are kept.
  void reorder(const std::vector<std::int32_t>& order);

  // The whole state, and a Simulation that continues from it bitwise (same config and kernel).
  // from_state checks that the arrays fit the config and each other (std::invalid_argument);
  // the values themselves are the caller's business (checkpoint.hpp validates them).
  SimulationState export_state() const;
  static Simulation from_state(Config config, KernelKind kernel, SimulationState state);

 private:
  Simulation(Config config, KernelKind kernel, SimulationState&& state);  // from_state
  void initialize_lattice();  // G1
  void initialize_velocities();  // G2
  // The pair list from the neighbour list, which is rebuilt from cells first when from_cells or
  // when what is left of its skin does not cover the pair list's (and the particles re-ordered
  // then, if kReorderInterval steps passed).
  void rebuild_pairs(bool from_cells) { rebuild_pairs(from_cells, list_scales()); }
  // The arrays' largest radius and speed, and the pair list's skin from them (pair_skin).
  struct ListScales {
    double r_max, speed, skin;
  };
  ListScales list_scales() const;
  // rebuild_pairs for scales the caller has just taken (list_scales), so that a step that asked
  // neighbors_due first does not scan the particles again. With `results_follow`, the caller
  // runs the contact loop on every pair before anything reads the pair results, so only their
  // flags are carried, without kApartZeroed: the loop then writes every result.
  void rebuild_pairs(bool from_cells, const ListScales& scales, bool results_follow = false);
  // Whether rebuild_pairs(from_cells) rebuilds the neighbour list first (and so may re-order the
  // particles), for the pair list's skin.
  bool neighbors_due(bool from_cells, double skin) const;
  // Clears kApartZeroed on every pair, for history or results that did not come from a contact
  // loop (a state from elsewhere, rows replaced by key, a caller's writes).
  void forget_zeroed_pairs();
  double largest_speed() const;
  double build_skin(double r_max, double speed) const;  // neighbor.skin r_max, or wider while particles are fast
  static constexpr std::int64_t kListSteps = 100;  // the steps a neighbour list should last at least
  double pair_skin(double r_max, double speed) const;  // the pair list's skin: what kPairListSteps steps can close
  static constexpr std::int64_t kPairListSteps = 50;
  void compute_forces(double dt);      // B1/B2 from the current velocities, then contacts
  void add_contact_forces(double dt);  // the contact kernel and the ordered sum into F, q
  std::size_t part_boundary() const;   // first pair of the second part (the pair count: one part)
  // The owner split (set_threads): whether this configuration wants it (two threads, rows, a
  // short pair list), whether the particles are in id order (memory index = id), which it
  // needs, and rebuild_pairs()' choice of the split for the pairs just filtered, in key order:
  // whether the next interval splits at all (split_chooser_), and if so, the particles
  // [0, owner_particles_) and the pairs of first particles among them go to thread 0, at a share
  // of an estimated step's work that follows the threads' measured busy time (owner_lists() then
  // lists what the arranged pairs need). refresh_split() rebuilds the lists after a setter
  // changed the wish.
  bool owner_wanted() const;
  bool keeps_id_order() const;  // two or more threads, a short pair list: the particles in id order
  bool in_id_order() const;
  void choose_owner_split();
  void owner_lists();
  void refresh_split();
  void prepare_parts();                // sizes the touching lists, part sums and packed copy
  bool uses_packed_copy() const;       // whether the kernel reads the particles packed (packed.hpp)
  kernels::ParticleView kernel_view() const;  // with the packed copy when the kernel uses it
  // The kernel on part 0 or 1 of the pairs and their ordered sum into F, q (part 0) or
  // part_sums_ (part 1). Returns the part's largest overlap.
  double contact_part(double dt, int part, const kernels::ParticleView& particles);
  // contact_part in its two halves: the kernel on the part's pairs (returns their largest
  // overlap), then their ordered sum. Under the owner split the second part's sum reads results
  // of the first part's pairs (owner_cross_), so every kernel comes before every sum.
  double contact_kernel(double dt, int part, const kernels::ParticleView& particles);
  void contact_sum(int part);
  void check_overlaps() const;         // safety.max_overlap, pair by pair; throws NumericalError
  double volume_fraction_in(const std::vector<std::size_t>& by_id) const;  // by_id: index_by_id()
  bool damping_on() const;
  void advance_phase();
  // One step; with defer_kick its second half kick is left owed (kick_owed_) for the next
  // step's first half or settle(), unless the step ends a phase.
  void take_step(bool defer_kick);
  void settle();  // applies an owed second half kick, with its finiteness check
  void check_particles();  // the checks of mutable_particles(), if it was called since the last
  // Throws the NumericalError of a non-finite position or velocity found in step `step` at time
  // `time` (by default the last step taken, steps_, and time_), naming the first particle (in
  // memory order) whose position or velocity is not finite.
  [[noreturn]] void throw_non_finite() const;
  [[noreturn]] void throw_non_finite(std::int64_t step, double time) const;

  Config config_;
  KernelKind kernel_;
  int threads_ = 1;
  static constexpr int kParts = 2;
  std::size_t split_pairs_ = kSplitPairs;
  bool contacts_first_ = true;
  // Rebuilds store the contacts first when fewer than this fraction of the candidates touch.
  static constexpr double kContactsFirstBelow = 0.95;
  Particles particles_;
  PairList neighbors_;  // pairs within build_skin(), from cells; the pair list is filtered from it
  PairList pairs_;      // pairs within pair_skin(): the kernel's candidates
  ContactTable history_;
  PairResults results_;
  ContactTable spare_history_;  // the storage rebuild_pairs() merges into, then swaps in
  PairResults spare_results_;
  std::vector<std::uint64_t> old_keys_;  // rebuild_pairs()'s copy of the keys before the rebuild
  std::vector<std::int32_t> old_by_key_;  // and of their slots in key order
  std::vector<std::uint8_t> front_;      // rebuild_pairs(): which new pairs touched in the last step
  std::vector<std::int32_t> old_row_, arranged_old_row_;  // rebuild_pairs(): each new pair's old row, or -1
  aligned_vector<double> packed_;  // the kernel's packed copy, refilled every step, or the particles' rows (below)
  // The particles in rows (set_particle_rows): packed_ with the inverse mass and inertia in its
  // free lanes 10 and 11, and force_rows_, [fx fy fz tx][ty tz 0 0] per particle. While
  // rows_current_ they are the particles' newest copy and particles_' x, v, w, radius, mass,
  // inverses, F and q are not; every public call returns with the arrays current again.
  aligned_vector<double> force_rows_;
  bool particle_rows_ = true, rows_current_ = false;
  bool rows_grown_ = false;  // a growth step since import_rows(): export_rows() sets the masses
  std::int64_t row_steps_ = 0;
  bool rows_possible() const;  // the rows' conditions but the parts: rows on, a SIMD kernel, packed
  bool rows_apply() const;  // whether this step keeps the particles in rows
  // Whether the second part of the pairs sums into part_sums_, added per particle afterwards
  // (split pairs; the owner split sums both parts into the rows or F and q, in key order).
  bool sums_apart() const;
  void import_rows();
  void export_rows();
  // What a filter of the pair list reads (positions, radii, velocities) from the rows into the
  // arrays; the rows stay the particles' newest copy.
  void export_positions();
  std::array<std::vector<std::int32_t>, kParts> touching_;  // each part's pairs in contact, in storage order
  std::array<std::vector<std::int32_t>, kParts> touching_by_key_;  // the same in key order, when they differ
  std::array<bool, kParts> sum_as_stored_{};  // whether at least 7/8 of each part's front touched last step
  aligned_vector<double> part_sums_;  // the second part's F and q sums: fx, fy, fz, tx, ty, tz, n each
  // The owner split (set_threads). Thread 0 owns the rows of particles [0, owner_particles_)
  // and sums the first part (its first particles' pairs) with owner_second_: the second
  // particles as pairs().second(), but row n (a spare row past the particles, never read)
  // for those of thread 1. Thread 1 first adds those pairs' second-particle terms, owner_cross_
  // (their slots, in key order), then sums the second part.
  bool owner_active_ = false;
  std::size_t owner_particles_ = 0, owner_boundary_ = 0;
  aligned_vector<std::int32_t> owner_second_;
  std::vector<std::int32_t> owner_cross_;
  // The balance of the split: thread 0's share of the estimated work, the estimates of the last
  // choice, and each thread's busy time since then (time-stamp counter), a cache line each.
  double owner_share_ = 0.5, fixed_share_ = 0.0;
  OwnerSplit owner_mode_ = OwnerSplit::Measured;
  std::int64_t owner_steps_ = 0;
  double owner_work_[kParts] = {0.0, 0.0};
  std::vector<double> owner_work_by_particle_;  // choose_owner_split()'s estimate, kept between rebuilds
  struct alignas(64) BusyCycles {
    std::uint64_t cycles = 0;
  };
  BusyCycles owner_busy_[kParts];
  // One thread or the owner split, chosen at each rebuild from the step times of both
  // (split_chooser.hpp) while the split is wanted (split_measured_), and this interval's steps
  // and cycles so far.
  SplitChooser split_chooser_;
  bool split_measured_ = false;
  int split_settling_ = 0;  // steps of the interval still to pass unmeasured
  std::uint64_t split_steps_ = 0, split_cycles_ = 0;
  std::vector<std::uint64_t> history_keys_;  // keys of history_ rows while history_keyed_apart_
  bool history_keyed_apart_ = false;
  std::int64_t next_reorder_step_ = 0, reorders_ = 0;
  Phase phase_ = Phase::Growth;
  double time_ = 0.0, phase_start_ = 0.0, dt_ = 0.0;
  double volume_fraction_ = 0.0, min_radius_ = 0.0;
  std::int64_t steps_ = 0;
  bool particles_unchecked_ = false;  // mutable_particles() was called since check_particles()
  bool kick_owed_ = false;  // velocities are at the half step; the last step's kick is owed
  double owed_half_ = 0.0;  // the half time step of that kick
};

}  // namespace swell

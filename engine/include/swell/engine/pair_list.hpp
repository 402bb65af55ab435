#pragma once
// Candidate pairs within a_i + a_j + skin, with id_i < id_j, and the rebuild test that accounts
// for displacement and radius growth since the last build. A build or filter stores them sorted
// by key (id_i, id_j); arrange() may then store the pairs in contact first (storage order), and
// by_key() gives the key order back.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "swell/engine/aligned.hpp"
#include "swell/engine/cell_list.hpp"
#include "swell/engine/keyed_rows.hpp"
#include "swell/engine/particles.hpp"
#include "swell/kernels/arrays.hpp"

namespace swell {

inline std::uint64_t pair_key(std::int32_t id_i, std::int32_t id_j) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(id_i)) << 32) | static_cast<std::uint32_t>(id_j);
}

class PairList {
 public:
  // Everything a rebuild leaves behind and the rebuild test reads, for checkpoints: restoring it
  // continues the list bitwise. The cell list is not part of it: only build() reads it, and
  // build() makes it anew.
  struct State {
    std::vector<std::int32_t> first, second;
    std::vector<std::uint64_t> keys;
    std::vector<double> x0, y0, z0, r0;  // positions and radii at the last build
    double skin = 0.0, travel = 0.0, growth = 1.0, r_max0 = 0.0;
    std::int64_t builds = 0;
  };
  State export_state() const;
  void import_state(const State& state);

  // Finds every pair with minimum-image distance < a_i + a_j + skin. Remembers positions and
  // radii for the rebuild test.
  void build(const Particles& particles, double box_length, double skin);
  // The pairs of `wider` (in key order: never arranged) now within a_i + a_j + skin: a
  // subsequence, so sorted by key as well. Complete (every pair within the skin) while
  // skin <= wider.skin_left(). No cell list.
  void filter(const PairList& wider, const Particles& particles, double box_length, double skin);
  // Re-stores the pairs (which must be in key order) so that within [0, boundary) and within
  // [boundary, size()) those with front[k] != 0 (k: key order) come first, each group in key
  // order. The kernel then finds the contacts side by side in full batches; the force sum walks
  // them in key order through by_key() and key_rank(), so no result depends on this order.
  void arrange(const std::vector<std::uint8_t>& front, std::size_t boundary);
  // True when some pair outside the list may have come into contact: twice the largest
  // displacement plus twice the largest radius increase reaches the skin.
  bool needs_rebuild(const Particles& particles) const;
  // The cheap form of the same test, used every step: the engine reports a bound on how far
  // any particle moved (largest speed times dt) and the common growth factor of the radii.
  void note_step(double max_travel, double growth_factor) {
    travel_ += max_travel;
    growth_ *= growth_factor;
  }
  // True when the bounds can close the skin (twice the travel plus twice the largest radius
  // increase). It is never false while needs_rebuild() is true: the travel bound is at least
  // every displacement; the margin covers the round-off of the position updates.
  bool stale() const { return bounds().stale_after(0.0, 1.0); }
  // How much of the skin the bounds have not closed: every pair outside the list is still
  // farther apart than this (negative when stale).
  double skin_left() const { return skin_ - bounds().closing(0.0, 1.0); }
  // The bounds noted so far, as a value: threads that decide on a rebuild test a copy taken
  // before the step, which the rebuild by one of them cannot change under the others.
  struct Bounds {
    double travel, growth, r_max0, skin;
    // Whether note_step(max_travel, growth_factor) would make the list stale.
    bool stale_after(double max_travel, double growth_factor) const {
      return closing(max_travel, growth_factor) >= skin;
    }
    // The bound on how much any gap closed since the build, after note_step(max_travel, growth_factor).
    double closing(double max_travel, double growth_factor) const {
      const double t = travel + max_travel, g = growth * growth_factor;
      return 2.0 * t * (1.0 + 1e-9) + 2.0 * r_max0 * (g - 1.0) * (1.0 + 1e-9);
    }
  };
  Bounds bounds() const { return {travel_, growth_, r_max0_, skin_}; }

  std::size_t size() const { return key_.size(); }
  const std::vector<std::uint64_t>& keys() const { return key_; }  // storage order
  // The storage slots in ascending key order; empty while the pairs are stored in key order.
  const std::vector<std::int32_t>& by_key() const { return by_key_; }
  // Each slot's place in key order (its index in by_key()); empty while by_key() is.
  const std::vector<std::int32_t>& key_rank() const { return rank_; }
  // The first slot after the front of part 0 or 1 (arrange()); size() while the pairs are in
  // key order, when the whole list counts as front.
  std::size_t front_end(int part) const { return front_end_[part == 0 ? 0 : 1]; }
  KeyedRows rows() const { return {key_, by_key_}; }
  // Whether the storage fits parts split at `boundary`: in key order, or arranged for it.
  bool arranged_for(std::size_t boundary) const { return by_key_.empty() || arranged_boundary_ == boundary; }
  // The slot of the pair with this key, or size() if it is not in the list.
  std::size_t find(std::uint64_t key) const;
  const aligned_vector<std::int32_t>& first() const { return i_; }
  const aligned_vector<std::int32_t>& second() const { return j_; }
  // With the particles' row offsets in the kernel's packed copy where the list keeps them (a
  // filtered, arranged or imported list), so that the kernel need not compute them on every call
  // (steps 1.01-1.04 times as fast, the most in the dense states: docs/benchmarks.md,
  // "Twenty-seventh session").
  kernels::PairView view() const {
    const bool rows = i_row_.size() == i_.size() && !i_.empty();
    return {i_.data(), j_.data(), rows ? i_row_.data() : nullptr, rows ? j_row_.data() : nullptr};
  }
  const CellList& cells() const { return cells_; }  // of the last build(); empty after import_state()
  double skin() const { return skin_; }
  std::int64_t builds() const { return builds_; }

 private:
  void remember_build(const Particles& particles, double skin);  // positions, radii and bounds reset
  void in_key_order();  // forgets an arrangement: the pairs as stored are in key order
  void packed_rows();   // i_row_ and j_row_ from i_ and j_, after a filter, an arrangement or an import
  CellList cells_;
  aligned_vector<std::int32_t> i_, j_;
  aligned_vector<std::int32_t> i_row_, j_row_;  // kPackedStride * i_, * j_; empty after build()
  std::vector<std::uint64_t> key_;
  std::vector<std::int32_t> by_key_, rank_;  // empty in key order
  std::vector<std::uint64_t> spare_key_;      // arrange()'s storage, kept between calls
  aligned_vector<std::int32_t> spare_i_, spare_j_;
  std::size_t front_end_[2] = {0, 0};
  std::size_t arranged_boundary_ = 0;  // the part boundary arrange() was given
  aligned_vector<double> x0_, y0_, z0_, r0_;
  double skin_ = 0.0;
  double travel_ = 0.0, growth_ = 1.0, r_max0_ = 0.0;
  std::int64_t builds_ = 0;
};

}  // namespace swell

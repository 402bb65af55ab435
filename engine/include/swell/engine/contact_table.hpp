#pragma once
// Contact history, one row per candidate pair, structure of arrays parallel to the pair list
// (design.md). Kept across pair-list rebuilds by a linear merge of the old and new sorted keys.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "swell/engine/aligned.hpp"
#include "swell/kernels/arrays.hpp"

namespace swell {

struct ContactTable {
  aligned_vector<double> max_overlap;
  aligned_vector<double> slide_x, slide_y, slide_z;
  aligned_vector<double> roll_x, roll_y, roll_z;
  aligned_vector<double> twist_x, twist_y, twist_z;

  std::size_t size() const { return max_overlap.size(); }
  void resize(std::size_t n);  // new rows are zero
  kernels::HistoryView view();
  // Rows for new_keys into *this, carrying over the rows of `old` (keyed by old_keys) whose key
  // appears in both, zero elsewhere (keys sorted). Every row is overwritten and the storage
  // kept: no allocation once the arrays are large enough, for the frequent pair-list filtering.
  void merge_from(const ContactTable& old, const std::vector<std::uint64_t>& old_keys,
                  const std::vector<std::uint64_t>& new_keys);
};

// Per-pair results of the contact kernel, parallel to the pair list.
struct PairResults {
  aligned_vector<double> fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, normal_force, overlap;
  aligned_vector<std::uint8_t> flags;
  void resize(std::size_t n);
  kernels::PairResultView view();
  void merge_from(const PairResults& old, const std::vector<std::uint64_t>& old_keys,
                  const std::vector<std::uint64_t>& new_keys);  // as ContactTable::merge_from
};

}  // namespace swell

#pragma once
// Contact history, one row per candidate pair, structure of arrays parallel to the pair list
// (design.md), in the pair list's storage order. Kept across pair-list rebuilds by a linear merge
// of the old and new keys in ascending order.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "swell/engine/aligned.hpp"
#include "swell/engine/keyed_rows.hpp"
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
  // Rows for new_rows into *this, carrying over the rows of `old` (keyed by old_rows) whose key
  // appears in both, zero elsewhere. Every row is overwritten and the storage kept: no
  // allocation once the arrays are large enough. It finds the old rows anew (a map of one int a
  // row, made per call); the frequent pair-list filtering finds them once and calls carry_from.
  void merge_from(const ContactTable& old, const KeyedRows& old_rows, const KeyedRows& new_rows);
  // The same, with the old row of each new row given (old_row_of_each; -1: a new row, zero).
  void carry_from(const ContactTable& old, const std::vector<std::int32_t>& from);
};

// Per-pair results of the contact kernel, parallel to the pair list.
struct PairResults {
  aligned_vector<double> fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, normal_force, overlap;
  aligned_vector<std::uint8_t> flags;
  void resize(std::size_t n);
  kernels::PairResultView view();
  void merge_from(const PairResults& old, const KeyedRows& old_rows, const KeyedRows& new_rows);  // as ContactTable's
  void carry_from(const PairResults& old, const std::vector<std::int32_t>& from);                  // as ContactTable's
  // The flags only, kApartZeroed cleared, and the other rows sized but left as they are: for a
  // contact loop that writes every row before anyone reads them.
  void carry_flags_from(const PairResults& old, const std::vector<std::int32_t>& from);
};

}  // namespace swell

#pragma once
// Contact history, one row per candidate pair, parallel to the pair list (design.md), in the
// pair list's storage order, and the kernel's per-pair results. Both keep their fields blocked
// as the kernels read them (kernels/arrays.hpp: pair q's value of field f at
// blocked_slot(q) + kPairBlock f); at(field, q) reads and writes one value. Kept across
// pair-list rebuilds by a linear merge of the old and new keys in ascending order.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "swell/engine/aligned.hpp"
#include "swell/engine/keyed_rows.hpp"
#include "swell/kernels/arrays.hpp"

namespace swell {

// The ten fields of a row of blocked storage: at(field, q), column(field).
class BlockedRows {
 public:
  std::size_t size() const { return rows_; }
  double& at(std::size_t field, std::size_t q) { return blocks_[kernels::blocked_index(q, field)]; }
  double at(std::size_t field, std::size_t q) const { return blocks_[kernels::blocked_index(q, field)]; }
  std::vector<double> column(std::size_t field) const;                     // the field's values, row by row
  void set_column(std::size_t field, const std::vector<double>& values);  // values.size() == size()

 protected:
  void resize_rows(std::size_t n);  // rows past the old size are zero
  void resize_rows_uninitialized(std::size_t n);  // rows past the old size hold anything
  void assign_zero_rows(std::size_t n);  // n rows, all zero
  // Rows for `from` (old_row_of_each; -1: a new row, zero), carried from `old`.
  void carry_rows_from(const BlockedRows& old, const std::vector<std::int32_t>& from);
  double* blocks() { return blocks_.data(); }

 private:
  aligned_vector<double> blocks_;
  std::size_t rows_ = 0;
};

class ContactTable : public BlockedRows {
 public:
  using Field = kernels::HistoryField;  // kernels::kMaxOverlap ...
  void resize(std::size_t n) { resize_rows(n); }  // new rows are zero
  kernels::HistoryView view() { return kernels::blocked_history(blocks()); }
  // Rows for new_rows into *this, carrying over the rows of `old` (keyed by old_rows) whose key
  // appears in both, zero elsewhere. Every row is overwritten and the storage kept: no
  // allocation once the arrays are large enough. It finds the old rows anew (a map of one int a
  // row, made per call); the frequent pair-list filtering finds them once and calls carry_from.
  void merge_from(const ContactTable& old, const KeyedRows& old_rows, const KeyedRows& new_rows);
  // The same, with the old row of each new row given (old_row_of_each; -1: a new row, zero).
  void carry_from(const ContactTable& old, const std::vector<std::int32_t>& from) { carry_rows_from(old, from); }
};

// Per-pair results of the contact kernel, parallel to the pair list: the ten force fields
// blocked (at), the overlap and the flags as plain arrays.
class PairResults : public BlockedRows {
 public:
  using Field = kernels::ResultField;  // kernels::kFx ...
  aligned_vector<double> overlap;
  aligned_vector<std::uint8_t> flags;
  void resize(std::size_t n);  // every row zero
  kernels::PairResultView view() { return kernels::blocked_results(blocks(), overlap.data(), flags.data()); }
  void merge_from(const PairResults& old, const KeyedRows& old_rows, const KeyedRows& new_rows);  // as ContactTable's
  void carry_from(const PairResults& old, const std::vector<std::int32_t>& from);                  // as ContactTable's
  // The flags only, kApartZeroed cleared, and the other rows sized but left as they are: for a
  // contact loop that writes every row before anyone reads them.
  void carry_flags_from(const PairResults& old, const std::vector<std::int32_t>& from);
};

}  // namespace swell

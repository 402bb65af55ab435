#include "swell/engine/contact_table.hpp"

#include <stdexcept>

#include "swell/kernels/params.hpp"

namespace swell {

using kernels::blocked_size;
using kernels::blocked_slot;
using kernels::field_offset;
using kernels::kBlockFields;

std::vector<double> BlockedRows::column(std::size_t field) const {
  std::vector<double> values(rows_);
  for (std::size_t q = 0; q < rows_; ++q) values[q] = at(field, q);
  return values;
}

void BlockedRows::set_column(std::size_t field, const std::vector<double>& values) {
  if (values.size() != rows_) throw std::invalid_argument("BlockedRows::set_column: the values are not one per row");
  for (std::size_t q = 0; q < rows_; ++q) at(field, q) = values[q];
}

void BlockedRows::resize_rows_uninitialized(std::size_t n) {
  blocks_.resize(blocked_size(n));
  rows_ = n;
}

void BlockedRows::resize_rows(std::size_t n) {
  const std::size_t old = rows_;
  resize_rows_uninitialized(n);
  // The rows past the old size may lie in the old last block, which holds what it held.
  for (std::size_t q = old; q < n; ++q)
    for (std::size_t f = 0; f < kBlockFields; ++f) at(f, q) = 0.0;
}

void BlockedRows::assign_zero_rows(std::size_t n) {
  blocks_.assign(blocked_size(n), 0.0);
  rows_ = n;
}

void BlockedRows::carry_rows_from(const BlockedRows& old, const std::vector<std::int32_t>& from) {
  const std::size_t n = from.size();
  resize_rows_uninitialized(n);
  double* __restrict to = blocks_.data();
  const double* __restrict source = old.blocks_.data();
  for (std::size_t b = 0; b < n; ++b) {
    double* row = to + blocked_slot(b);
    if (from[b] >= 0) {
      const double* was = source + blocked_slot(static_cast<std::size_t>(from[b]));
      for (std::size_t f = 0; f < kBlockFields; ++f) row[field_offset(f)] = was[field_offset(f)];
    } else {
      for (std::size_t f = 0; f < kBlockFields; ++f) row[field_offset(f)] = 0.0;
    }
  }
}

void ContactTable::merge_from(const ContactTable& old, const KeyedRows& old_rows, const KeyedRows& new_rows) {
  std::vector<std::int32_t> from;
  old_row_of_each(old_rows, new_rows, from);
  carry_from(old, from);
}

void PairResults::resize(std::size_t n) {
  assign_zero_rows(n);
  overlap.assign(n, 0.0);
  flags.assign(n, 0);
}

void PairResults::merge_from(const PairResults& old, const KeyedRows& old_rows, const KeyedRows& new_rows) {
  std::vector<std::int32_t> from;
  old_row_of_each(old_rows, new_rows, from);
  carry_from(old, from);
}

void PairResults::carry_from(const PairResults& old, const std::vector<std::int32_t>& from) {
  const std::size_t n = from.size();
  carry_rows_from(old, from);
  overlap.resize(n);
  flags.resize(n);
  for (std::size_t b = 0; b < n; ++b) {
    const bool carried = from[b] >= 0;
    const auto q = static_cast<std::size_t>(carried ? from[b] : 0);
    overlap[b] = carried ? old.overlap[q] : 0.0;
    flags[b] = carried ? old.flags[q] : 0;
  }
}

void PairResults::carry_flags_from(const PairResults& old, const std::vector<std::int32_t>& from) {
  const std::size_t n = from.size();
  resize_rows_uninitialized(n);
  overlap.resize(n);
  flags.resize(n);
  constexpr auto keep = static_cast<std::uint8_t>(~kernels::kApartZeroed);
  for (std::size_t b = 0; b < n; ++b)
    flags[b] = from[b] >= 0 ? static_cast<std::uint8_t>(old.flags[static_cast<std::size_t>(from[b])] & keep) : 0;
}

}  // namespace swell

#pragma once
// Per-pair rows found by pair key, whatever order they are stored in: what the merges of history
// and results across pair-list rebuilds walk.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace swell {

// Rows known by their pair keys: row r has key keys[r], and by_key lists the rows in ascending
// key order (empty: the rows are in that order already).
struct KeyedRows {
  const std::vector<std::uint64_t>& keys;
  const std::vector<std::int32_t>& by_key;
  std::size_t size() const { return keys.size(); }
  std::size_t row(std::size_t k) const { return by_key.empty() ? k : static_cast<std::size_t>(by_key[k]); }
  std::uint64_t key(std::size_t k) const { return keys[row(k)]; }
};

// Calls both(old_row, new_row) for every key present in both, and only_new(new_row) for every
// other new row: one pass over the two in key order.
template <class Both, class OnlyNew>
void for_every_new_row(const KeyedRows& old_rows, const KeyedRows& new_rows, Both both, OnlyNew only_new) {
  std::size_t a = 0;
  for (std::size_t b = 0; b < new_rows.size(); ++b) {
    const std::uint64_t key = new_rows.key(b);
    while (a < old_rows.size() && old_rows.key(a) < key) ++a;
    if (a < old_rows.size() && old_rows.key(a) == key) both(old_rows.row(a), new_rows.row(b));
    else only_new(new_rows.row(b));
  }
}

// from[new_row] = the old row of the same key, or -1 where the key is new: one walk, whose
// result carries every table (ContactTable::carry_from, PairResults::carry_from) at a rebuild.
// `from` keeps its storage.
inline void old_row_of_each(const KeyedRows& old_rows, const KeyedRows& new_rows, std::vector<std::int32_t>& from) {
  from.resize(new_rows.size());
  for_every_new_row(
      old_rows, new_rows, [&](std::size_t a, std::size_t b) { from[b] = static_cast<std::int32_t>(a); },
      [&](std::size_t b) { from[b] = -1; });
}

}  // namespace swell

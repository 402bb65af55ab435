#pragma once
// The pairs in contact, in pair order, from the per-pair flags: the list the ordered force sum
// walks. Most candidates of a loose packing are apart, so this scan runs over several times
// more pairs than the sum does.
#include <cstddef>
#include <cstdint>

namespace swell::kernels {

// Slots `out` needs beyond the pair count: the vector path stores whole blocks.
constexpr std::size_t kTouchingListSlack = 16;

// Writes the indices q in [begin, end) with flags[q] & kTouching to out (ascending) and returns
// their count; out holds at least end - begin + kTouchingListSlack entries.
std::size_t list_touching(const std::uint8_t* flags, std::size_t begin, std::size_t end, std::int32_t* out);
// The touching list `list` (count entries, ascending) of a part stored as two runs, each in key
// order: the slots before `split` and those from it on. rank[q] is slot q's place in key order.
// Returns `list` itself when one run is empty, else `out` (count entries) with the two merged.
const std::int32_t* touching_in_key_order(const std::int32_t* list, std::size_t count, std::int32_t split,
                                          const std::int32_t* rank, std::int32_t* out);
// The same without the vector path, for tests.
std::size_t list_touching_scalar(const std::uint8_t* flags, std::size_t begin, std::size_t end, std::int32_t* out);

}  // namespace swell::kernels

#include "swell/kernels/touching_list.hpp"

#include <immintrin.h>

#include <algorithm>

#include "swell/kernels/params.hpp"

namespace swell::kernels {

std::size_t list_touching_scalar(const std::uint8_t* flags, std::size_t begin, std::size_t end, std::int32_t* out) {
  std::size_t count = 0;
  for (std::size_t q = begin; q < end; ++q) {  // branch-free: the pair is written, kept if it touches
    out[count] = static_cast<std::int32_t>(q);
    count += flags[q] & kTouching;
  }
  return count;
}

std::size_t list_touching(const std::uint8_t* flags, std::size_t begin, std::size_t end, std::int32_t* out) {
  std::size_t count = 0, q = begin;
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VL__)
  // Sixteen flags at a time: their touching bits as a mask, the indices of the set lanes packed
  // to the front of a vector (vpcompressd into a register: the form that compresses into memory
  // is slow on AMD Zen 4), and the whole vector stored, the next block overwriting what is past
  // the count.
  const __m512i step = _mm512_set1_epi32(16);
  __m512i index = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(begin)),
                                   _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
  const __m128i bit = _mm_set1_epi8(static_cast<char>(kTouching));
  for (; q + 16 <= end; q += 16) {
    const __m128i f = _mm_loadu_si128(reinterpret_cast<const __m128i*>(flags + q));
    const __mmask16 touching = _mm_test_epi8_mask(f, bit);
    _mm512_storeu_si512(out + count, _mm512_maskz_compress_epi32(touching, index));
    count += static_cast<std::size_t>(__builtin_popcount(touching));
    index = _mm512_add_epi32(index, step);
  }
#endif
  return count + list_touching_scalar(flags, q, end, out + count);
}

const std::int32_t* touching_in_key_order(const std::int32_t* list, std::size_t count, std::int32_t split,
                                          const std::int32_t* rank, std::int32_t* out) {
  const std::size_t mid = static_cast<std::size_t>(std::lower_bound(list, list + count, split) - list);
  if (mid == 0 || mid == count) return list;
  // Few contacts form between filters, so the second run is usually short: each of its entries
  // is placed by a binary search in the first, and the stretches between are copied whole.
  const auto before = [rank](std::int32_t q, std::int32_t r) { return rank[q] < r; };
  const std::int32_t* a = list;
  std::int32_t* o = out;
  for (std::size_t b = mid; b < count; ++b) {
    const std::int32_t* at = std::lower_bound(a, list + mid, rank[list[b]], before);
    o = std::copy(a, at, o);
    *o++ = list[b];
    a = at;
  }
  std::copy(a, list + mid, o);
  return out;
}

}  // namespace swell::kernels

#include "swell/kernels/touching_list.hpp"

#include <immintrin.h>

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

}  // namespace swell::kernels

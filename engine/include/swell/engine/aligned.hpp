#pragma once
// 64-byte aligned storage for the structure-of-arrays data (one cache line, one AVX-512 load).
#include <vector>
#include <xsimd/xsimd.hpp>

namespace swell {
template <class T>
using aligned_vector = std::vector<T, xsimd::aligned_allocator<T, 64>>;
}  // namespace swell

#include <immintrin.h>

#include "swell/kernels/packed.hpp"

namespace swell::kernels {

void pack_particles(const ParticleView& p, std::size_t n, double* packed) { pack_particles(p, 0, n, packed); }

void pack_particles(const ParticleView& p, std::size_t begin, std::size_t end, double* packed) {
  std::size_t k = begin;
#if defined(__AVX512F__)
  // Eight particles at a time: four field vectors become eight 4-double rows, whose 128-bit
  // halves are interleaved by two unpacks and two two-source permutes.
  const __m512i lo = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);    // rows m, m+4
  const __m512i hi = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);  // rows m+2, m+6
  auto rows = [&](__m512d a, __m512d b, __m512d c, __m512d d, double* out) {
    const __m512d ab0 = _mm512_unpacklo_pd(a, b), ab1 = _mm512_unpackhi_pd(a, b);
    const __m512d cd0 = _mm512_unpacklo_pd(c, d), cd1 = _mm512_unpackhi_pd(c, d);
    // abN holds (a_m, b_m) for m = N, N+2, N+4, N+6 in its 128-bit lanes; likewise cdN.
    const __m512d r04 = _mm512_permutex2var_pd(ab0, lo, cd0), r26 = _mm512_permutex2var_pd(ab0, hi, cd0);
    const __m512d r15 = _mm512_permutex2var_pd(ab1, lo, cd1), r37 = _mm512_permutex2var_pd(ab1, hi, cd1);
    const __m512d both[4] = {r04, r15, r26, r37};
    for (int m = 0; m < 4; ++m) {
      _mm256_store_pd(out + kPackedStride * static_cast<std::size_t>(m), _mm512_castpd512_pd256(both[m]));
      _mm256_store_pd(out + kPackedStride * static_cast<std::size_t>(m + 4), _mm512_extractf64x4_pd(both[m], 1));
    }
  };
  const __m512d zero = _mm512_setzero_pd();
  for (; k + 8 <= end; k += 8) {
    double* out = packed + kPackedStride * k;
    rows(_mm512_loadu_pd(p.x + k), _mm512_loadu_pd(p.y + k), _mm512_loadu_pd(p.z + k), _mm512_loadu_pd(p.radius + k), out);
    rows(_mm512_loadu_pd(p.vx + k), _mm512_loadu_pd(p.vy + k), _mm512_loadu_pd(p.vz + k), _mm512_loadu_pd(p.wx + k),
         out + 4);
    rows(_mm512_loadu_pd(p.wy + k), _mm512_loadu_pd(p.wz + k), zero, zero, out + 8);
  }
#endif
  for (; k < end; ++k) {
    double* out = packed + kPackedStride * k;
    const double values[kPackedStride] = {p.x[k],  p.y[k],  p.z[k],  p.radius[k], p.vx[k], p.vy[k],
                                          p.vz[k], p.wx[k], p.wy[k], p.wz[k],     0.0,     0.0};
    for (std::size_t f = 0; f < kPackedStride; ++f) out[f] = values[f];
  }
}

}  // namespace swell::kernels

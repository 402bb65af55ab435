#include <immintrin.h>

#include <xsimd/xsimd.hpp>

#include "swell/kernels/contact_law.hpp"
#include "swell/kernels/contact_loop.hpp"

namespace swell::kernels {
namespace {

template <class T>
struct Traits;

template <>
struct Traits<double> {
  static constexpr std::size_t width = 1;
  static double load(const double* p) { return *p; }
  static double gather(const double* base, const std::int32_t* index) { return base[*index]; }
  static void store(double* p, double v) { *p = v; }
};

template <class A>
struct Traits<xsimd::batch<double, A>> {
  using B = xsimd::batch<double, A>;
  static constexpr std::size_t width = B::size;
  static B load(const double* p) { return B::load_unaligned(p); }
  static void store(double* p, const B& v) { v.store_unaligned(p); }
  // Hardware gathers with the pair list's 32-bit indices.
  static B gather(const double* base, const std::int32_t* index) {
#if defined(__AVX512F__)
    if constexpr (width == 8)
      return B(_mm512_i32gather_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(index)), base, 8));
#endif
#if defined(__AVX2__)
    if constexpr (width == 4)
      return B(_mm256_i32gather_pd(base, _mm_loadu_si128(reinterpret_cast<const __m128i*>(index)), 8));
#endif
    alignas(64) double lanes[width];
    for (std::size_t l = 0; l < width; ++l) lanes[l] = base[index[l]];
    return B::load_aligned(lanes);
  }
};

// One block of width(T) pairs starting at k.
template <class T>
void block(const ParticleView& p, const PairView& pairs, const HistoryView& h, const PairResultView& out,
           std::size_t k, double box_length, const ContactParams& params, double dt) {
  using Tr = Traits<T>;
  constexpr std::size_t W = Tr::width;
  const std::int32_t* ii = pairs.i + k;
  const std::int32_t* jj = pairs.j + k;
  auto gi = [&](const double* a) { return Tr::gather(a, ii); };
  auto gj = [&](const double* a) { return Tr::gather(a, jj); };
  const T L(box_length), inverse_L(1.0 / box_length);
  lanes::Vec3<T> branch{gi(p.x) - gj(p.x), gi(p.y) - gj(p.y), gi(p.z) - gj(p.z)};
  branch.x = branch.x - L * lanes::round(branch.x * inverse_L);  // minimum image
  branch.y = branch.y - L * lanes::round(branch.y * inverse_L);
  branch.z = branch.z - L * lanes::round(branch.z * inverse_L);
  const T radius_i = gi(p.radius), radius_j = gj(p.radius);
  if constexpr (W > 1) {
    // A batch of pairs that are all apart (the common case among the candidates of the dilute
    // phase) needs only its overlap and the N8 reset, not the law.
    const T overlap = radius_i + radius_j - lanes::norm(branch);
    if (xsimd::none(overlap > T(0.0))) {
      Tr::store(out.overlap + k, overlap);
      for (double* a : {out.fx, out.fy, out.fz, out.tix, out.tiy, out.tiz, out.tjx, out.tjy, out.tjz,
                        out.normal_force, h.max_overlap, h.slide_x, h.slide_y, h.slide_z, h.roll_x, h.roll_y,
                        h.roll_z, h.twist_x, h.twist_y, h.twist_z})
        Tr::store(a + k, T(0.0));
      for (std::size_t l = 0; l < W; ++l) out.flags[k + l] = 0;
      return;
    }
  }
  const BodyLanes<T> bi{{gi(p.vx), gi(p.vy), gi(p.vz)}, {gi(p.wx), gi(p.wy), gi(p.wz)}, radius_i};
  const BodyLanes<T> bj{{gj(p.vx), gj(p.vy), gj(p.vz)}, {gj(p.wx), gj(p.wy), gj(p.wz)}, radius_j};
  HistoryLanes<T> hist{Tr::load(h.max_overlap + k),
                       {Tr::load(h.slide_x + k), Tr::load(h.slide_y + k), Tr::load(h.slide_z + k)},
                       {Tr::load(h.roll_x + k), Tr::load(h.roll_y + k), Tr::load(h.roll_z + k)},
                       {Tr::load(h.twist_x + k), Tr::load(h.twist_y + k), Tr::load(h.twist_z + k)}};
  const ContactLanes<T> r = contact_law(branch, bi, bj, hist, params, T(dt));
  Tr::store(h.max_overlap + k, hist.max_overlap);
  Tr::store(h.slide_x + k, hist.sliding.x), Tr::store(h.slide_y + k, hist.sliding.y), Tr::store(h.slide_z + k, hist.sliding.z);
  Tr::store(h.roll_x + k, hist.rolling.x), Tr::store(h.roll_y + k, hist.rolling.y), Tr::store(h.roll_z + k, hist.rolling.z);
  Tr::store(h.twist_x + k, hist.torsion.x), Tr::store(h.twist_y + k, hist.torsion.y), Tr::store(h.twist_z + k, hist.torsion.z);
  Tr::store(out.fx + k, r.force_i.x), Tr::store(out.fy + k, r.force_i.y), Tr::store(out.fz + k, r.force_i.z);
  Tr::store(out.tix + k, r.torque_i.x), Tr::store(out.tiy + k, r.torque_i.y), Tr::store(out.tiz + k, r.torque_i.z);
  Tr::store(out.tjx + k, r.torque_j.x), Tr::store(out.tjy + k, r.torque_j.y), Tr::store(out.tjz + k, r.torque_j.z);
  Tr::store(out.normal_force + k, r.normal_force);
  Tr::store(out.overlap + k, r.overlap);
  if constexpr (W == 1) {
    out.flags[k] = static_cast<std::uint8_t>((r.touching ? kTouching : 0) | (r.sliding ? kSliding : 0) |
                                             (r.rolling_limit ? kRollingLimit : 0) |
                                             (r.torsion_limit ? kTorsionLimit : 0) | (r.adhesive ? kAdhesive : 0));
  } else {
    bool m[5][W];
    r.touching.store_unaligned(m[0]);
    r.sliding.store_unaligned(m[1]);
    r.rolling_limit.store_unaligned(m[2]);
    r.torsion_limit.store_unaligned(m[3]);
    r.adhesive.store_unaligned(m[4]);
    for (std::size_t l = 0; l < W; ++l)
      out.flags[k + l] = static_cast<std::uint8_t>((m[0][l] ? kTouching : 0) | (m[1][l] ? kSliding : 0) |
                                                   (m[2][l] ? kRollingLimit : 0) | (m[3][l] ? kTorsionLimit : 0) |
                                                   (m[4][l] ? kAdhesive : 0));
  }
}

template <class T>
void loop(const ParticleView& p, const PairView& pairs, const HistoryView& h, const PairResultView& out,
          std::size_t begin, std::size_t end, double box_length, const ContactParams& params, double dt) {
  constexpr std::size_t W = Traits<T>::width;
  std::size_t k = begin;
  for (; k + W <= end; k += W) block<T>(p, pairs, h, out, k, box_length, params, dt);
  for (; k < end; ++k) block<double>(p, pairs, h, out, k, box_length, params, dt);
}

}  // namespace

bool simd_available(SimdArch arch) {
  switch (arch) {
    case SimdArch::Best: return true;
#if XSIMD_WITH_AVX2
    case SimdArch::Avx2: return true;
#endif
#if XSIMD_WITH_AVX512F
    case SimdArch::Avx512: return true;
#endif
    default: return false;
  }
}

std::size_t simd_width(SimdArch arch) {
  switch (arch) {
    case SimdArch::Best: return xsimd::batch<double>::size;
#if XSIMD_WITH_AVX2
    case SimdArch::Avx2: return xsimd::batch<double, xsimd::avx2>::size;
#endif
#if XSIMD_WITH_AVX512F
    case SimdArch::Avx512: return xsimd::batch<double, xsimd::avx512f>::size;
#endif
    default: return 1;
  }
}

const char* simd_name(SimdArch arch) {
  switch (arch) {
    case SimdArch::Best: return xsimd::default_arch::name();
    case SimdArch::Avx2: return "avx2";
    case SimdArch::Avx512: return "avx512f";
  }
  return "?";
}

void contact_loop_simd(SimdArch arch, const ParticleView& p, const PairView& pairs, const HistoryView& h,
                       const PairResultView& out, std::size_t begin, std::size_t end, double box_length,
                       const ContactParams& params, double dt) {
  switch (arch) {
#if XSIMD_WITH_AVX2
    case SimdArch::Avx2: return loop<xsimd::batch<double, xsimd::avx2>>(p, pairs, h, out, begin, end, box_length, params, dt);
#endif
#if XSIMD_WITH_AVX512F
    case SimdArch::Avx512:
      return loop<xsimd::batch<double, xsimd::avx512f>>(p, pairs, h, out, begin, end, box_length, params, dt);
#endif
    default: return loop<xsimd::batch<double>>(p, pairs, h, out, begin, end, box_length, params, dt);
  }
}

}  // namespace swell::kernels

#include <immintrin.h>

#include <xsimd/xsimd.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "swell/kernels/contact_law.hpp"
#include "swell/kernels/contact_loop.hpp"
#include "swell/kernels/packed.hpp"

namespace swell::kernels {
namespace {

template <class T>
struct Traits;

// The pairs as the batches read them: their particles' indices and, when the particles are
// packed, the same particles' row offsets in the packed copy (index * kPackedStride), for the
// pairs from row_base on (pair k's at i_row[k - row_base]). Unpacked, the row pointers are the
// index pointers, never read.
struct Pairs {
  const std::int32_t *i, *j;
  const std::int32_t *i_row, *j_row;
  std::size_t row_base;
};

template <class T>
struct Positions {
  T x, y, z, radius;
};

template <>
struct Traits<double> {
  static constexpr std::size_t width = 1;
  static double load(const double* p) { return *p; }
  static void store(double* p, double v) { *p = v; }
  static Positions<double> positions(const ParticleView& p, const std::int32_t* index, const std::int32_t* rows) {
    // The packed rows when given, as the batches read them: an engine that keeps its particles
    // in the rows (Simulation::set_particle_rows) does not keep the arrays up to date meanwhile.
    if (p.packed) {
      const double* r = p.packed + *rows;
      return {r[0], r[1], r[2], r[3]};
    }
    const auto k = static_cast<std::size_t>(*index);
    return {p.x[k], p.y[k], p.z[k], p.radius[k]};
  }
  static BodyLanes<double> body(const ParticleView& p, const std::int32_t* index, const std::int32_t* rows, double radius) {
    if (p.packed) {
      const double* r = p.packed + *rows;
      return {{r[4], r[5], r[6]}, {r[7], r[8], r[9]}, radius};
    }
    const auto k = static_cast<std::size_t>(*index);
    return {{p.vx[k], p.vy[k], p.vz[k]}, {p.wx[k], p.wy[k], p.wz[k]}, radius};
  }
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
  // Group g (four doubles) of the packed particles index[0..width), transposed into four
  // batches: one 256-bit load per particle and a few shuffles, where the hardware supports it.
  // `rows` are the particles' row offsets in the packed copy (Pairs::i_row).
  static void packed_group(const double* packed, const std::int32_t* rows, std::size_t g, B out[4]) {
    const double* row[width];
    for (std::size_t l = 0; l < width; ++l) {
      // Keeps the offset in a general register, where it feeds the loads' addressing modes:
      // vectorized, the addresses cost a vector multiply and eight extractions on the pipes the
      // law needs (about 4% of the kernel).
      std::int64_t offset = rows[l];
      __asm__("" : "+r"(offset));
      row[l] = packed + offset + 4 * g;
    }
#if defined(__AVX512F__)
    if constexpr (width == 8) {
      __m512d a[4];
      for (int m = 0; m < 4; ++m)
        a[m] = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_load_pd(row[m])), _mm256_load_pd(row[m + 4]), 1);
      // unpacks pair the rows' fields in 128-bit lanes; two-source permutes gather the lanes
      const __m512d b0 = _mm512_unpacklo_pd(a[0], a[1]), b1 = _mm512_unpackhi_pd(a[0], a[1]);
      const __m512d b2 = _mm512_unpacklo_pd(a[2], a[3]), b3 = _mm512_unpackhi_pd(a[2], a[3]);
      const __m512i even = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
      const __m512i odd = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
      out[0] = B(_mm512_permutex2var_pd(b0, even, b2));
      out[1] = B(_mm512_permutex2var_pd(b1, even, b3));
      out[2] = B(_mm512_permutex2var_pd(b0, odd, b2));
      out[3] = B(_mm512_permutex2var_pd(b1, odd, b3));
      return;
    }
#endif
#if defined(__AVX2__)
    if constexpr (width == 4) {
      const __m256d r0 = _mm256_load_pd(row[0]), r1 = _mm256_load_pd(row[1]);
      const __m256d r2 = _mm256_load_pd(row[2]), r3 = _mm256_load_pd(row[3]);
      const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
      const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
      out[0] = B(_mm256_permute2f128_pd(t0, t2, 0x20));
      out[1] = B(_mm256_permute2f128_pd(t1, t3, 0x20));
      out[2] = B(_mm256_permute2f128_pd(t0, t2, 0x31));
      out[3] = B(_mm256_permute2f128_pd(t1, t3, 0x31));
      return;
    }
#endif
    for (std::size_t f = 0; f < 4; ++f) {
      alignas(64) double lanes[width];
      for (std::size_t l = 0; l < width; ++l) lanes[l] = row[l][f];
      out[f] = B::load_aligned(lanes);
    }
  }
  static Positions<B> positions(const ParticleView& p, const std::int32_t* index, const std::int32_t* rows) {
    if (p.packed) {
      B g[4];
      packed_group(p.packed, rows, 0, g);
      return {g[0], g[1], g[2], g[3]};
    }
    return {gather(p.x, index), gather(p.y, index), gather(p.z, index), gather(p.radius, index)};
  }
  static BodyLanes<B> body(const ParticleView& p, const std::int32_t* index, const std::int32_t* rows, const B& radius) {
    if (p.packed) {
      B g1[4], g2[4];
      packed_group(p.packed, rows, 1, g1);
      packed_group(p.packed, rows, 2, g2);
      return {{g1[0], g1[1], g1[2]}, {g1[3], g2[0], g2[1]}, radius};
    }
    return {{gather(p.vx, index), gather(p.vy, index), gather(p.vz, index)},
            {gather(p.wx, index), gather(p.wy, index), gather(p.wz, index)},
            radius};
  }
};

// Lane l's truth as bit l.
template <class A>
std::uint64_t lane_bits(const xsimd::batch_bool<double, A>& m) {
  constexpr std::size_t W = xsimd::batch_bool<double, A>::size;
#if defined(__AVX512F__)
  if constexpr (W == 8) return static_cast<__mmask8>(m);
#endif
#if defined(__AVX__)
  if constexpr (W == 4) return static_cast<std::uint64_t>(_mm256_movemask_pd(m));
#endif
  bool lanes[W];
  m.store_unaligned(lanes);
  std::uint64_t bits = 0;
  for (std::size_t l = 0; l < W; ++l) bits |= static_cast<std::uint64_t>(lanes[l]) << l;
  return bits;
}

// Bit l of `bits` to bit 0 of byte l (little endian: byte l is lane l's flags).
inline std::uint64_t spread_to_bytes(std::uint64_t bits) {
#if defined(__BMI2__)
  return _pdep_u64(bits, 0x0101010101010101ULL);
#else
  std::uint64_t bytes = 0;
  for (unsigned l = 0; l < 8; ++l) bytes |= ((bits >> l) & 1ULL) << (8 * l);
  return bytes;
#endif
}

// The flag bytes of W lanes with kApartZeroed in those whose bit is not set in `touching`.
template <std::size_t W>
std::uint64_t apart_zeroed_bytes(std::uint64_t touching) {
  return spread_to_bytes(~touching & ((1ULL << W) - 1)) * kApartZeroed;
}

// Whether each of the W pairs from `flags` whose bit is not set in `touching` is marked
// kApartZeroed (and nothing else).
template <std::size_t W>
bool apart_lanes_zeroed(const std::uint8_t* flags, std::uint64_t touching) {
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, flags, W);
  const std::uint64_t apart = spread_to_bytes(~touching & ((1ULL << W) - 1)) * 0xFF;
  return (bytes & apart) == apart_zeroed_bytes<W>(touching);
}

// What every block of one loop shares, computed once per loop.
struct LoopConstants {
  const ContactParams& params;
  const LawConstants& law;
  double box_length, inverse_box_length, dt;
  LoopConstants(const ContactParams& p, const LawConstants& l, double box, double step)
      : params(p), law(l), box_length(box), inverse_box_length(1.0 / box), dt(step) {}
};

// Pair indices whose law is run later in full batches (see block()).
using Deferred = std::vector<std::int32_t>;

// One block of width(T) pairs starting at k. With `deferred`, a batch in which only a few pairs
// touch (the common case while the packing is loose: many candidates, few contacts) gets its
// overlaps and the N8 reset of the pairs apart, and its touching pairs are appended to
// `deferred`, to be computed in full batches by run_deferred().
// Inlined into its loops: as a call it saved six registers and set up an aligned 2.3 kB stack
// frame for every batch, and the kernel ran about 6% slower (docs/benchmarks.md, "Sixteenth
// session").
template <class T>
SWELL_INLINE void block(const ParticleView& p, const Pairs& pairs, const HistoryView& h, const PairResultView& out,
                        std::size_t k, const LoopConstants& c, Deferred* deferred) {
  using Tr = Traits<T>;
  constexpr std::size_t W = Tr::width;
  const std::int32_t* ii = pairs.i + k;
  const std::int32_t* jj = pairs.j + k;
  const std::int32_t* ii_row = pairs.i_row + (k - pairs.row_base);
  const std::int32_t* jj_row = pairs.j_row + (k - pairs.row_base);
  const Positions<T> pi = Tr::positions(p, ii, ii_row), pj = Tr::positions(p, jj, jj_row);
  const T L(c.box_length), inverse_L(c.inverse_box_length);
  lanes::Vec3<T> branch{pi.x - pj.x, pi.y - pj.y, pi.z - pj.z};
  // The minimum image. L times the rounded quotient (0 or +-1) is exact, so fusing it changes
  // no bit, only the instruction count.
  branch.x = lanes::fnma(L, lanes::round(branch.x * inverse_L), branch.x);
  branch.y = lanes::fnma(L, lanes::round(branch.y * inverse_L), branch.y);
  branch.z = lanes::fnma(L, lanes::round(branch.z * inverse_L), branch.z);
  const T radius_i = pi.radius, radius_j = pj.radius;
  if constexpr (W > 1) {
    // A batch of pairs that are all apart (the common case among the candidates of the dilute
    // phase) needs only its overlap and the N8 reset, not the law.
    const T overlap = radius_i + radius_j - lanes::norm(branch);
    const auto touching = overlap > T(0.0);
    const std::uint64_t bits = lane_bits(touching);
    // Deferring costs a copy in and out per pair, about a sixth of a batch (bench_kernels).
    if (bits == 0 || (deferred && __builtin_popcountll(bits) < static_cast<int>(W / 2))) {
      Tr::store(out.overlap + k, overlap);
      // Pairs found apart and zeroed before need no more: their 21 other rows hold zeros. So a
      // batch of such pairs is done, and one with a few new contacts among them (the common
      // sparse batch behind the front) needs only those deferred. The touching lanes' flags,
      // results and history come from run_deferred, which writes them all.
      if (!apart_lanes_zeroed<W>(out.flags + k, bits)) {
        double* const results = out.fx + blocked_slot(k);
        double* const history = h.max_overlap + blocked_slot(k);
        for (std::size_t f = 0; f < kBlockFields; ++f) Tr::store(results + field_offset(f), T(0.0));
        const std::uint64_t apart = apart_zeroed_bytes<W>(bits);
        std::memcpy(out.flags + k, &apart, W);
        for (std::size_t f = 0; f < kBlockFields; ++f) {
          double* const a = history + field_offset(f);
          Tr::store(a, bits == 0 ? T(0.0) : lanes::select(touching, Tr::load(a), T(0.0)));
        }
      }
      for (std::uint64_t b = bits; b; b &= b - 1)
        deferred->push_back(static_cast<std::int32_t>(k + static_cast<std::size_t>(__builtin_ctzll(b))));
      return;
    }
  }
  const BodyLanes<T> bi = Tr::body(p, ii, ii_row, radius_i), bj = Tr::body(p, jj, jj_row, radius_j);
  // The blocked history and results (arrays.hpp): a batch's fields lie kPairBlock values apart
  // from one base, so its twenty loads and stores need two addresses, not twenty pointers, which
  // the loop had to load again for each batch.
  double* const hb = h.max_overlap + blocked_slot(k);
  double* const rb = out.fx + blocked_slot(k);
  auto history = [hb](std::size_t f) __attribute__((always_inline)) { return hb + field_offset(f); };
  auto results = [rb](std::size_t f) __attribute__((always_inline)) { return rb + field_offset(f); };
  HistoryLanes<T> hist{Tr::load(history(kMaxOverlap)),
                       {Tr::load(history(kSlideX)), Tr::load(history(kSlideY)), Tr::load(history(kSlideZ))},
                       {Tr::load(history(kRollX)), Tr::load(history(kRollY)), Tr::load(history(kRollZ))},
                       {Tr::load(history(kTwistX)), Tr::load(history(kTwistY)), Tr::load(history(kTwistZ))}};
  const ContactLanes<T> r = contact_law(branch, bi, bj, hist, c.params, c.law, T(c.dt));
  Tr::store(history(kMaxOverlap), hist.max_overlap);
  Tr::store(history(kSlideX), hist.sliding.x), Tr::store(history(kSlideY), hist.sliding.y);
  Tr::store(history(kSlideZ), hist.sliding.z);
  Tr::store(history(kRollX), hist.rolling.x), Tr::store(history(kRollY), hist.rolling.y);
  Tr::store(history(kRollZ), hist.rolling.z);
  Tr::store(history(kTwistX), hist.torsion.x), Tr::store(history(kTwistY), hist.torsion.y);
  Tr::store(history(kTwistZ), hist.torsion.z);
  Tr::store(results(kFx), r.force_i.x), Tr::store(results(kFy), r.force_i.y), Tr::store(results(kFz), r.force_i.z);
  Tr::store(results(kTix), r.torque_i.x), Tr::store(results(kTiy), r.torque_i.y), Tr::store(results(kTiz), r.torque_i.z);
  Tr::store(results(kTjx), r.torque_j.x), Tr::store(results(kTjy), r.torque_j.y), Tr::store(results(kTjz), r.torque_j.z);
  Tr::store(results(kNormalForce), r.normal_force);
  Tr::store(out.overlap + k, r.overlap);
  if constexpr (W == 1) {
    out.flags[k] = static_cast<std::uint8_t>(r.touching ? kTouching | (r.sliding ? kSliding : 0) |
                                                              (r.rolling_limit ? kRollingLimit : 0) |
                                                              (r.torsion_limit ? kTorsionLimit : 0) |
                                                              (r.adhesive ? kAdhesive : 0)
                                                        : kApartZeroed);
  } else {
    // One bit per lane for each flag, spread into the lanes' bytes.
    const std::uint64_t bits[5] = {lane_bits(r.touching), lane_bits(r.sliding), lane_bits(r.rolling_limit),
                                   lane_bits(r.torsion_limit), lane_bits(r.adhesive)};
    std::uint64_t bytes = apart_zeroed_bytes<W>(bits[0]);
    for (unsigned f = 0; f < 5; ++f) bytes |= spread_to_bytes(bits[f]) << f;
    std::memcpy(out.flags + k, &bytes, W);
  }
}

// Up to one batch of pairs, `count` of them from `list`, through the law at once: their
// indices, history, flags and results copied into a batch-sized staging block, the lanes past
// `count` filled with copies of the first pair, and the first `count` lanes' results copied
// back. A lane's result depends on its own pair only, so a pair gets the same bits here as in
// place or alone.
template <class T>
SWELL_INLINE void staged_block(const ParticleView& p, const Pairs& pairs, const HistoryView& h,
                               const PairResultView& out, const std::int32_t* list, std::size_t count,
                               const LoopConstants& c) {
  constexpr std::size_t W = Traits<T>::width;
  alignas(64) std::int32_t si[W], sj[W], si_row[W], sj_row[W];
  // One block of the blocked layout (its first W pairs used), as block() reads it at k = 0.
  alignas(64) double sh[kBlockFields][kPairBlock], s_overlap[W];
  // Zeros: a batch of pairs all apart and zeroed before writes no result (block), and its
  // pairs' results are zeros.
  alignas(64) double so[kBlockFields][kPairBlock] = {};
  alignas(64) std::uint8_t sf[W];
  for (std::size_t l = 0; l < W; ++l) {
    const auto q = static_cast<std::size_t>(list[l < count ? l : 0]);
    si[l] = pairs.i[q], sj[l] = pairs.j[q];
    si_row[l] = pairs.i_row[q - pairs.row_base], sj_row[l] = pairs.j_row[q - pairs.row_base];
    const double* const history = h.max_overlap + blocked_slot(q);
    for (std::size_t f = 0; f < kBlockFields; ++f) sh[f][l] = history[field_offset(f)];
    sf[l] = out.flags[q];  // read where every lane is apart (block's test of pairs zeroed before)
  }
  const Pairs staged_pairs{si, sj, si_row, sj_row, 0};
  block<T>(p, staged_pairs, blocked_history(&sh[0][0]), blocked_results(&so[0][0], s_overlap, sf), 0, c, nullptr);
  for (std::size_t l = 0; l < count; ++l) {
    const auto q = static_cast<std::size_t>(list[l]);
    double* const history = h.max_overlap + blocked_slot(q);
    double* const results = out.fx + blocked_slot(q);
    for (std::size_t f = 0; f < kBlockFields; ++f)
      history[field_offset(f)] = sh[f][l], results[field_offset(f)] = so[f][l];
    out.overlap[q] = s_overlap[l];
    out.flags[q] = sf[l];
  }
}

// The deferred pairs (with the pairs after the last full batch of the loop) in batches,
// staged (staged_block); a last single pair alone at T = double. The law of one contact is a
// chain of dependent operations that takes about as long as a batch of eight (bench_kernels:
// 53 ns a pair alone, 7 pairs 370 ns one after another), so a batch pays from two pairs on. Not
// inlined into loop: a second copy of the law in the loop made the steps 5-13% slower.
template <class T>
[[gnu::noinline]] void run_deferred(const ParticleView& p, const Pairs& pairs, const HistoryView& h,
                                    const PairResultView& out, const Deferred& list, const LoopConstants& c) {
  constexpr std::size_t W = Traits<T>::width;
  for (std::size_t d = 0; d < list.size(); d += W) {
    const std::size_t count = std::min(W, list.size() - d);
    if (count == 1) block<double>(p, pairs, h, out, static_cast<std::size_t>(list[d]), c, nullptr);
    else staged_block<T>(p, pairs, h, out, list.data() + d, count, c);
  }
}

// Every lane's result depends on that pair alone (batch-level tests only skip work), so the
// deferral, which depends on the neighbours in the batch and on the range, changes no bit.
template <class T>
void loop(const ParticleView& p, const PairView& pairs, const HistoryView& h, const PairResultView& out,
          std::size_t begin, std::size_t end, double box_length, const ContactParams& params, double dt) {
  // The law's constants are read through a pointer the compiler cannot trace, so that it reads
  // each from memory into the instruction that uses it (an embedded broadcast), batch by batch.
  // Seen as the loop's own, they were broadcast once into vector registers, which the law
  // needs: 18 more accesses to stack slots in the AVX-512 loop, and the kernel about 2% slower
  // (docs/benchmarks.md, "Twenty-second session").
  const LawConstants law(params);
  const LawConstants* opaque = &law;
  __asm__("" : "+r"(opaque));
  const LoopConstants c(params, *opaque, box_length, dt);
  constexpr std::size_t W = Traits<T>::width;
  thread_local Deferred deferred;
  deferred.clear();
  // Each pair's rows in the packed copy, as the caller keeps them (PairView::i_row) or else
  // once per call, instead of in each of a batch's three groups (an index load, a multiply, a
  // shift and an add per particle, all in general registers), which had been a third of a
  // batch's instructions (docs/benchmarks.md).
  thread_local std::vector<std::int32_t> rows_i, rows_j;
  Pairs with_rows{pairs.i, pairs.j, pairs.i, pairs.j, 0};
  if (p.packed && pairs.i_row && pairs.j_row) {
    with_rows = {pairs.i, pairs.j, pairs.i_row, pairs.j_row, 0};
  } else if (p.packed) {
    if (rows_i.size() < end - begin) rows_i.resize(end - begin), rows_j.resize(end - begin);
    constexpr auto stride = static_cast<std::int32_t>(kPackedStride);
    for (std::size_t q = begin; q < end; ++q)
      rows_i[q - begin] = stride * pairs.i[q], rows_j[q - begin] = stride * pairs.j[q];
    with_rows = {pairs.i, pairs.j, rows_i.data(), rows_j.data(), begin};
  }
  std::size_t k = begin;
  // A batch must start at a multiple of W to lie in one block of the history and results.
  for (; k < end && k % W != 0; ++k) deferred.push_back(static_cast<std::int32_t>(k));
  for (; k + W <= end; k += W) block<T>(p, with_rows, h, out, k, c, &deferred);
  // The pairs after the last full batch join the deferred ones, which they fill up.
  for (; k < end; ++k) deferred.push_back(static_cast<std::int32_t>(k));
  run_deferred<T>(p, with_rows, h, out, deferred, c);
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
  if (!is_blocked(h) || !is_blocked(out))
    throw std::invalid_argument("contact_loop_simd: the history and results must be blocked views (blocked_history, blocked_results)");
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

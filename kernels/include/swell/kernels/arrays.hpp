#pragma once
// Array views the contact loops read and write. Kernels know nothing of the engine's
// containers: they get raw pointers to structure-of-arrays data, the pairs' history and
// results in blocks of eight pairs (below).
#include <cstddef>
#include <cstdint>

namespace swell::kernels {

struct ParticleView {
  const double *x, *y, *z;
  const double *vx, *vy, *vz;
  const double *wx, *wy, *wz;
  const double *radius;
  // Optional: the same values packed per particle (packed.hpp). The SIMD loop loads from it
  // when given and gathers from the arrays above otherwise; the results are the same.
  const double *packed = nullptr;
};

struct PairView {
  const std::int32_t *i, *j;  // local particle indices; id(i) < id(j)
  // Optional: the same pairs' particles as offsets of their rows in ParticleView::packed
  // (kPackedStride * i, kPackedStride * j), kept by whoever keeps the pairs; the loops compute
  // them on every call when not given. Read only with a packed copy.
  const std::int32_t *i_row = nullptr, *j_row = nullptr;
};

// History and per-pair results are stored in blocks of kPairBlock pairs: a block holds the
// kPairBlock pairs' values of its first field, then of its second, and so on, so that pair k's
// value of field f is at blocks[blocked_slot(k) + kPairBlock * f]. A batch of pairs then reads
// and writes its ten history fields and its ten results in two runs of 640 bytes, not in twenty
// arrays, and the kernel streams through two arrays instead of twenty (BM_SimdKernel 1.2 times
// as fast at 7000 contacts, 1.3-1.6 times from 50,000: docs/benchmarks.md, "Thirtieth session").
// A batch of W <= kPairBlock pairs (W a power of two) starting at a multiple of W lies in one
// block, and each of its fields is W consecutive values.
inline constexpr std::size_t kPairBlock = 8;
inline constexpr std::size_t kBlockFields = 10;  // of the history, and of the blocked results
inline constexpr std::size_t blocked_slot(std::size_t k) {
  return k / kPairBlock * (kPairBlock * kBlockFields) + k % kPairBlock;
}
// The fields' places in a block, of the history and of the blocked results.
enum HistoryField : std::size_t { kMaxOverlap, kSlideX, kSlideY, kSlideZ, kRollX, kRollY, kRollZ, kTwistX, kTwistY, kTwistZ };
enum ResultField : std::size_t { kFx, kFy, kFz, kTix, kTiy, kTiz, kTjx, kTjy, kTjz, kNormalForce };
// Field f's offset within a block from a pair's slot, and where pair k's value of field f is.
inline constexpr std::size_t field_offset(std::size_t f) { return kPairBlock * f; }
inline constexpr std::size_t blocked_index(std::size_t k, std::size_t f) { return blocked_slot(k) + field_offset(f); }
// Values a blocked store of `rows` pairs holds (whole blocks).
inline constexpr std::size_t blocked_size(std::size_t rows) {
  return (rows + kPairBlock - 1) / kPairBlock * (kPairBlock * kBlockFields);
}

// Contact history, one row per candidate pair (model.md N2, S1-S6), blocked: pair k's values
// at field[blocked_slot(k)]. Made by blocked_history, so field f starts at max_overlap +
// kPairBlock * f (the kernel reads a batch's fields from one base; is_blocked checks it).
struct HistoryView {
  double *max_overlap;
  double *slide_x, *slide_y, *slide_z;
  double *roll_x, *roll_y, *roll_z;
  double *twist_x, *twist_y, *twist_z;
};

// Per-pair results; a later pass adds them to the particles in a fixed order. The ten force
// fields are blocked as the history (pair k's at field[blocked_slot(k)], field f at fx +
// kPairBlock * f, made by blocked_results); overlap and flags are plain arrays (pair k's at [k]).
struct PairResultView {
  double *fx, *fy, *fz;       // total contact force on i (normal + sliding); on j it is minus this
  double *tix, *tiy, *tiz;    // torque on i
  double *tjx, *tjy, *tjz;    // torque on j
  double *normal_force;       // f_n of N7 (0 when apart)
  double *overlap;            // delta (may be negative when apart)
  std::uint8_t *flags;        // ContactFlag bits
};

// The views of blocked stores: each field pointer at its field's offset (HistoryField,
// ResultField) from the block storage's start.
inline HistoryView blocked_history(double* blocks) {
  auto f = [blocks](HistoryField n) { return blocks + field_offset(n); };
  return {f(kMaxOverlap), f(kSlideX), f(kSlideY), f(kSlideZ), f(kRollX),
          f(kRollY),      f(kRollZ),  f(kTwistX), f(kTwistY), f(kTwistZ)};
}
inline PairResultView blocked_results(double* blocks, double* overlap, std::uint8_t* flags) {
  auto f = [blocks](ResultField n) { return blocks + field_offset(n); };
  return {f(kFx),  f(kFy),  f(kFz),  f(kTix),         f(kTiy), f(kTiz),
          f(kTjx), f(kTjy), f(kTjz), f(kNormalForce), overlap, flags};
}
// Whether the views' fields are laid out as blocked_history and blocked_results make them.
inline bool is_blocked(const HistoryView& h) {
  const HistoryView b = blocked_history(h.max_overlap - field_offset(kMaxOverlap));
  return h.slide_x == b.slide_x && h.slide_y == b.slide_y && h.slide_z == b.slide_z && h.roll_x == b.roll_x &&
         h.roll_y == b.roll_y && h.roll_z == b.roll_z && h.twist_x == b.twist_x && h.twist_y == b.twist_y &&
         h.twist_z == b.twist_z;
}
inline bool is_blocked(const PairResultView& r) {
  const PairResultView b = blocked_results(r.fx - field_offset(kFx), r.overlap, r.flags);
  return r.fy == b.fy && r.fz == b.fz && r.tix == b.tix && r.tiy == b.tiy && r.tiz == b.tiz && r.tjx == b.tjx &&
         r.tjy == b.tjy && r.tjz == b.tjz && r.normal_force == b.normal_force;
}

}  // namespace swell::kernels

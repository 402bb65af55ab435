#pragma once
// Array views the contact loops read and write. Kernels know nothing of the engine's
// containers: they get raw pointers to structure-of-arrays data.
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

// Contact history, one row per candidate pair (model.md N2, S1-S6).
struct HistoryView {
  double *max_overlap;
  double *slide_x, *slide_y, *slide_z;
  double *roll_x, *roll_y, *roll_z;
  double *twist_x, *twist_y, *twist_z;
};

// Per-pair results; a later pass adds them to the particles in a fixed order.
struct PairResultView {
  double *fx, *fy, *fz;       // total contact force on i (normal + sliding); on j it is minus this
  double *tix, *tiy, *tiz;    // torque on i
  double *tjx, *tjy, *tjz;    // torque on j
  double *normal_force;       // f_n of N7 (0 when apart)
  double *overlap;            // delta (may be negative when apart)
  std::uint8_t *flags;        // ContactFlag bits
};

}  // namespace swell::kernels

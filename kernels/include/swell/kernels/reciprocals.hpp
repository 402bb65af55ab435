#pragma once
// The three quotients of the law that need only the radii and the history, from one division.
#include "swell/kernels/lanes.hpp"

namespace swell::kernels {

template <class T>
struct Reciprocals {
  T radii;    // 1 / ((a_i + a_j) a_i a_j): d_ij and 1/d_ij (geometry)
  T plastic;  // 1 / (k2 2 a_i a_j) of the stored delta_max: k1/k2 (N4)
  T lengths;  // 1 / (|xi_s|^2 |xi_r|^2), zero lengths as 1: S1
};

// A division costs the kernel as much as a dozen multiplications, even off the path that waits
// for the distance: one reciprocal of the product gives each factor's, (b c) / (a b c) and so
// on, within a few ulp of its own division. Lanes whose product could leave the range where
// that holds (springs shrunk towards zero, say) take three divisions; each lane's result
// depends on its own values only.
template <class T>
SWELL_INLINE Reciprocals<T> reciprocals(const T& a, const T& b, const T& c) {
  const T ab = a * b, bc = b * c, ac = a * c;
  const T product = ab * c;
  const T r = T(1.0) / product;
  Reciprocals<T> out{bc * r, ac * r, ab * r};
  const auto safe = lanes::both(product >= T(1e-290), product <= T(1e290));
  if (!lanes::none(!safe)) {
    out.radii = lanes::select(safe, out.radii, T(1.0) / a);
    out.plastic = lanes::select(safe, out.plastic, T(1.0) / b);
    out.lengths = lanes::select(safe, out.lengths, T(1.0) / c);
  }
  return out;
}

}  // namespace swell::kernels

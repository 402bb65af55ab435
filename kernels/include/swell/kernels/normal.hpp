#pragma once
// Hysteretic elasto-plastic normal force with adhesion and dashpot (model.md N1-N7).
#include "swell/kernels/lanes.hpp"
#include "swell/kernels/params.hpp"

namespace swell::kernels {

// N3 over 2 a_i a_j for the stored delta_max: k2 2 a_i a_j, whose reciprocal gives N4's k1/k2
// as 2 k1 a_i a_j / (k2 2 a_i a_j) (Reciprocals::plastic).
template <class T>
SWELL_INLINE T plastic_stiffness(const T& max_overlap, const T& sum, const T& product, const NormalConstants& p,
                                 const PlasticityRange& range) {
  if (p.linear) return T(1.0);  // unused
  return lanes::fma(T(p.two_k1), product, T(range.slope) * (max_overlap * sum));
}

// Returns f_n; updates max_overlap (N2, N6). Lanes that do not touch are masked by the caller.
// inverse_d_ij = 1 / d_ij (the geometry has it without another division); k1_over_k2 is N4's
// quotient for the stored delta_max.
template <class T>
SWELL_INLINE T normal_force(const T& delta, const T& d_ij, const T& inverse_d_ij, const T& v_n, T& max_overlap,
                            const T& k1_over_k2, const NormalConstants& p, const PlasticityRange& range) {
  T f_el;
  if (p.linear) {
    f_el = T(p.k1) * delta;  // N1: plain linear spring
  } else {
    // N5 is one expression, but which line it is follows from N2: the un/reloading line of the
    // stored delta_max while delta does not pass it, the loading line k1 delta below delta*, and
    // k2_hat (delta - phi_f d_ij) beyond it. The first needs N3-N4 (a division) on the history
    // and the radii only, so it does not wait for the distance; the other two need no division.
    const T stored = max_overlap;
    // k2 by N3 itself rather than from k2 2 a_i a_j: with delta_max = 0 it is then k1 exactly,
    // which N6's guard (k2 != k1) needs.
    const T k2 = lanes::fma(T(p.k2_hat_minus_k1), stored * inverse_d_ij * T(range.inverse_star), T(p.k1));  // N3
    const T delta0 = (T(1.0) - k1_over_k2) * stored;  // N4
    f_el = k2 * (delta - delta0);                      // N5
    const auto loading = delta > stored;               // N2
    if (!lanes::none(loading)) {
      const T delta_star = T(range.star) * d_ij;  // N1
      const auto beyond = delta > delta_star;
      const T beyond_line = T(p.k2_hat) * lanes::fnma(T(range.phi_f), d_ij, delta);  // k2_hat (delta - phi_f d_ij)
      const T line = lanes::select(beyond, beyond_line, T(p.k1) * delta);
      f_el = lanes::select(loading, line, f_el);
      max_overlap = lanes::select(loading, lanes::min(delta, delta_star), stored);
    }
    const T adhesive_floor = T(p.minus_kc) * delta;
    const auto at_limit = lanes::both(f_el < adhesive_floor, k2 != T(p.k1));  // N6
    if (!lanes::none(at_limit)) {
      const T safe = lanes::select(at_limit, k2 - T(p.k1), T(1.0));
      max_overlap = lanes::select(at_limit, (k2 + T(p.kc)) / safe * delta, max_overlap);
      f_el = lanes::select(at_limit, adhesive_floor, f_el);
    }
  }
  return lanes::fnma(T(p.gamma), v_n, f_el);  // N7
}

}  // namespace swell::kernels

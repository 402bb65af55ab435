#pragma once
// The one spring-dashpot-Coulomb procedure of sliding, rolling and torsion (model.md S1-S6).
#include "swell/kernels/lanes.hpp"
#include "swell/kernels/params.hpp"

namespace swell::kernels {

// S1 exactly for the sliding and the rolling spring together: each into the tangent plane,
// its previous length kept. The two length ratios share one division (1/(p_s p_r) times p_r,
// p_s), unless the product of the squared projections could underflow.
template <class T>
SWELL_INLINE void rotate_exactly(lanes::Vec3<T>& a, lanes::Vec3<T>& b, const lanes::Vec3<T>& pa,
                                 const lanes::Vec3<T>& pb, const T& length_a, const T& length_b) {
  const T proj_a = lanes::dot(pa, pa), proj_b = lanes::dot(pb, pb);
  const auto keep_a = lanes::both(length_a != T(0.0), proj_a != T(0.0));
  const auto keep_b = lanes::both(length_b != T(0.0), proj_b != T(0.0));
  const T qa = lanes::select(keep_a, proj_a, T(1.0)), qb = lanes::select(keep_b, proj_b, T(1.0));
  const T product = qa * qb;
  const T reciprocal = T(1.0) / product;
  T ratio_a = length_a * (qb * reciprocal), ratio_b = length_b * (qa * reciprocal);
  const auto tiny = product < T(1e-280);
  if (!lanes::none(tiny)) {
    ratio_a = lanes::select(tiny, length_a / qa, ratio_a);
    ratio_b = lanes::select(tiny, length_b / qb, ratio_b);
  }
  a = pa * lanes::select(keep_a, lanes::sqrt(ratio_a), T(0.0));
  b = pb * lanes::select(keep_b, lanes::sqrt(ratio_b), T(0.0));
}

// A squared length, 1 where it is zero (a spring not yet stretched).
template <class T>
SWELL_INLINE T nonzero_or_one(const T& x) {
  return lanes::select(x != T(0.0), x, T(1.0));
}

// |a|^2 |b|^2 of the two stored springs, a zero length taken as 1: the quotient S1 needs, made
// with the law's other quotients of the history (Reciprocals::lengths).
template <class T>
SWELL_INLINE T spring_length_product(const lanes::Vec3<T>& a, const lanes::Vec3<T>& b) {
  return nonzero_or_one(lanes::dot(a, a)) * nonzero_or_one(lanes::dot(b, b));
}

// S1 for both springs. A spring stored last step lies in the old tangent plane, so with
// s = n . a and e = s^2 / |a|^2 (tiny: n turns little in a step) the projection a - s n needs
// the factor (1 - e)^(-1/2) = 1 + e/2 + 3e^2/8 + ... to keep the length; for e <= 1e-6 the
// terms left out are below 3.2e-19 of it. Its quotient, inverse_lengths = 1/(|a|^2 |b|^2)
// (spring_length_product), needs only the history, so it does not wait for the geometry.
// Lanes with a larger e (or a product that could underflow) take the exact form. Each lane's
// result depends on its own values only (the batch-level test just skips work): a pair gives
// the same bits in any batch and in the scalar remainder.
template <class T>
SWELL_INLINE void rotate_tangential(lanes::Vec3<T>& a, lanes::Vec3<T>& b, const lanes::Vec3<T>& n,
                                    const T& inverse_lengths) {
  const T length_a = lanes::dot(a, a), length_b = lanes::dot(b, b);
  const T sa = lanes::dot(n, a), sb = lanes::dot(n, b);
  const lanes::Vec3<T> pa = lanes::fnma(sa, n, a), pb = lanes::fnma(sb, n, b);
  // e_a = s_a^2 / |a|^2 as s_a^2 |b|^2 / (|a|^2 |b|^2)
  const T ea = sa * sa * (nonzero_or_one(length_b) * inverse_lengths);
  const T eb = sb * sb * (nonzero_or_one(length_a) * inverse_lengths);
  const auto series = lanes::both(ea <= T(1e-6), eb <= T(1e-6));
  const lanes::Vec3<T> ra = pa * lanes::fma(ea, lanes::fma(T(0.375), ea, T(0.5)), T(1.0));
  const lanes::Vec3<T> rb = pb * lanes::fma(eb, lanes::fma(T(0.375), eb, T(0.5)), T(1.0));
  if (lanes::none(!series)) {
    a = ra, b = rb;
    return;
  }
  lanes::Vec3<T> xa, xb;
  rotate_exactly(xa, xb, pa, pb, length_a, length_b);
  a = lanes::select(series, ra, xa);
  b = lanes::select(series, rb, xb);
}

// S1 + S2 for torsion, with the spring carried as its length along n (the spring is n times
// this): the projection of the stored spring onto the new n, plus the spin times dt.
template <class T>
SWELL_INLINE T integrate_torsion(const lanes::Vec3<T>& spring, const lanes::Vec3<T>& n, const T& spin, const T& dt) {
  return lanes::fma(spin, dt, lanes::dot(n, spring));
}

template <class T>
struct ModeLanes {
  lanes::Vec3<T> force;
  T trial_sq;  // |force|^2 of the trial force (S4)
  decltype(T() < T()) at_limit;
};

// S4-S5 on an already integrated spring: the trial force, and where it breaks the static limit.
template <class T>
SWELL_INLINE ModeLanes<T> trial_force(const lanes::Vec3<T>& spring, const lanes::Vec3<T>& velocity,
                                      const ModeConstants& p, const T& coulomb_normal_force) {
  ModeLanes<T> r;
  r.force = lanes::fnma(T(p.gamma), velocity, T(p.minus_k) * spring);  // S4
  r.trial_sq = lanes::dot(r.force, r.force);
  const T static_limit = T(p.mu_static) * coulomb_normal_force;  // F_N >= 0: compare squares
  r.at_limit = !(r.trial_sq <= static_limit * static_limit);     // S5
  return r;
}

// S6 on the lanes at the limit: the force cut to the dynamic limit, the spring to match. The
// scale limit / |f0| as (limit / |f0|^2) |f0|, so that its division and square root run side by
// side.
template <class T>
SWELL_INLINE void coulomb_limit(ModeLanes<T>& m, lanes::Vec3<T>& spring, const lanes::Vec3<T>& velocity,
                                const ModeConstants& p, const T& coulomb_normal_force) {
  const auto stick = !m.at_limit;
  const T limit = T(p.mu_dynamic) * coulomb_normal_force;
  const T trial_sq = lanes::select(stick, T(1.0), m.trial_sq);
  const T scale = (limit / trial_sq) * lanes::sqrt(trial_sq);
  const lanes::Vec3<T> dynamic = m.force * scale;
  const lanes::Vec3<T> cut = lanes::fma(T(p.gamma), velocity, dynamic) * T(p.minus_inverse_k);
  m.force = lanes::select(stick, m.force, dynamic);
  spring = lanes::select(stick, spring, cut);
}

// S4-S5 for torsion, on the spring's length along n (the force is n times the result).
template <class T>
struct AxialLanes {
  T force;
  decltype(T() < T()) at_limit;
};

template <class T>
SWELL_INLINE AxialLanes<T> axial_trial_force(const T& spring, const T& spin, const ModeConstants& p,
                                             const T& coulomb_normal_force) {
  AxialLanes<T> r;
  r.force = lanes::fnma(T(p.gamma), spin, T(p.minus_k) * spring);  // S4
  const T static_limit = T(p.mu_static) * coulomb_normal_force;
  r.at_limit = !(r.force * r.force <= static_limit * static_limit);  // S5
  return r;
}

// S6 for torsion: the dynamic limit with the sign of the trial force.
template <class T>
SWELL_INLINE void axial_coulomb_limit(AxialLanes<T>& m, T& spring, const T& spin, const ModeConstants& p,
                                      const T& coulomb_normal_force) {
  const auto stick = !m.at_limit;
  const T limit = T(p.mu_dynamic) * coulomb_normal_force;
  const T dynamic = lanes::select(m.force < T(0.0), -limit, limit);
  m.force = lanes::select(stick, m.force, dynamic);
  spring = lanes::select(stick, spring, lanes::fma(T(p.gamma), spin, dynamic) * T(p.minus_inverse_k));
}

}  // namespace swell::kernels

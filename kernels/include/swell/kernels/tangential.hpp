#pragma once
// The one spring-dashpot-Coulomb procedure of sliding, rolling and torsion (model.md S1-S6).
#include "swell/kernels/lanes.hpp"
#include "swell/kernels/params.hpp"

namespace swell::kernels {

// S1 for sliding and rolling: into the tangent plane, previous length kept.
template <class T>
SWELL_INLINE lanes::Vec3<T> rotate_tangential(const lanes::Vec3<T>& spring, const lanes::Vec3<T>& n) {
  // One square root of the length ratio instead of two lengths.
  const T length_sq = lanes::dot(spring, spring);
  const lanes::Vec3<T> projected = spring - n * lanes::dot(n, spring);
  const T projected_sq = lanes::dot(projected, projected);
  const auto keep = lanes::both(length_sq != T(0.0), projected_sq != T(0.0));
  const T scale = lanes::select(keep, lanes::sqrt(length_sq / lanes::select(keep, projected_sq, T(1.0))), T(0.0));
  return projected * scale;
}

// S1 + S2 for torsion: along n, integrated, projected onto n again.
template <class T>
SWELL_INLINE lanes::Vec3<T> integrate_torsion(const lanes::Vec3<T>& spring, const lanes::Vec3<T>& n,
                                 const lanes::Vec3<T>& velocity, const T& dt) {
  return n * lanes::dot(n, n * lanes::dot(n, spring) + velocity * dt);
}

template <class T>
struct ModeLanes {
  lanes::Vec3<T> force;
  decltype(T() < T()) at_limit;
};

// S4-S6 on an already integrated spring.
template <class T>
SWELL_INLINE ModeLanes<T> spring_dashpot_coulomb(lanes::Vec3<T>& spring, const lanes::Vec3<T>& velocity,
                                    const TangentialParams& p, const T& coulomb_normal_force) {
  const lanes::Vec3<T> trial = T(-p.k) * spring - T(p.gamma) * velocity;  // S4
  const T trial_sq = lanes::dot(trial, trial);
  const T static_limit = T(p.mu_static) * coulomb_normal_force;  // F_N >= 0: compare squares
  const auto stick = trial_sq <= static_limit * static_limit;      // S5
  ModeLanes<T> r;
  r.force = trial;
  r.at_limit = !stick;
  if (lanes::none(r.at_limit)) return r;  // the whole batch sticks: S6 is not needed
  const T limit = T(p.mu_dynamic) * coulomb_normal_force;  // S6
  const T scale = limit / lanes::sqrt(lanes::select(stick, T(1.0), trial_sq));
  const lanes::Vec3<T> dynamic = trial * scale;
  r.force = lanes::select(stick, trial, dynamic);
  const lanes::Vec3<T> cut = (dynamic + T(p.gamma) * velocity) * T(-1.0 / p.k);
  spring = lanes::select(stick, spring, cut);
  return r;
}

}  // namespace swell::kernels

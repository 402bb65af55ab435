#pragma once
// The one spring-dashpot-Coulomb procedure of sliding, rolling and torsion (model.md S1-S6).
#include "swell/kernels/lanes.hpp"
#include "swell/kernels/params.hpp"

namespace swell::kernels {

// S1 for sliding and rolling: into the tangent plane, previous length kept.
template <class T>
lanes::Vec3<T> rotate_tangential(const lanes::Vec3<T>& spring, const lanes::Vec3<T>& n) {
  const T length = lanes::norm(spring);
  const lanes::Vec3<T> projected = spring - n * lanes::dot(n, spring);
  const T projected_length = lanes::norm(projected);
  const auto keep = lanes::both(length != T(0.0), projected_length != T(0.0));
  const T scale = lanes::select(keep, length / lanes::select(keep, projected_length, T(1.0)), T(0.0));
  return projected * scale;
}

// S1 + S2 for torsion: along n, integrated, projected onto n again.
template <class T>
lanes::Vec3<T> integrate_torsion(const lanes::Vec3<T>& spring, const lanes::Vec3<T>& n,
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
ModeLanes<T> spring_dashpot_coulomb(lanes::Vec3<T>& spring, const lanes::Vec3<T>& velocity,
                                    const TangentialParams& p, const T& coulomb_normal_force) {
  const lanes::Vec3<T> trial = T(-p.k) * spring - T(p.gamma) * velocity;  // S4
  const T trial_norm = lanes::norm(trial);
  const auto stick = trial_norm <= T(p.mu_static) * coulomb_normal_force;  // S5
  const T limit = T(p.mu_dynamic) * coulomb_normal_force;                  // S6
  const T safe_norm = lanes::select(stick, T(1.0), trial_norm);
  const lanes::Vec3<T> dynamic{limit * trial.x / safe_norm, limit * trial.y / safe_norm, limit * trial.z / safe_norm};
  ModeLanes<T> r;
  r.force = lanes::select(stick, trial, dynamic);
  const lanes::Vec3<T> cut = -(dynamic + T(p.gamma) * velocity) / T(p.k);
  spring = lanes::select(stick, spring, cut);
  r.at_limit = !stick;
  return r;
}

}  // namespace swell::kernels

#pragma once
// Contact geometry and relative velocities (model.md section 0, K1-K4), for any lane type.
#include "swell/kernels/lanes.hpp"
#include "swell/kernels/params.hpp"

namespace swell::kernels {

template <class T>
struct BodyLanes {
  lanes::Vec3<T> velocity, angular_velocity;
  T radius;
};

template <class T>
struct Geometry {
  T distance, overlap, d_ij, lever_i, lever_j, lever;  // lever = L
  lanes::Vec3<T> normal;
};

template <class T>
SWELL_INLINE Geometry<T> contact_geometry(const lanes::Vec3<T>& branch, const T& radius_i, const T& radius_j, Lever lever) {
  Geometry<T> g;
  // Divisions cost as much as ten multiplications: one reciprocal for the normal (1 ulp from
  // branch / distance), and halving by multiplication (exact).
  g.distance = lanes::norm(branch);
  g.overlap = radius_i + radius_j - g.distance;
  g.normal = branch * (T(1.0) / g.distance);
  g.d_ij = T(2.0) * radius_i * radius_j / (radius_i + radius_j);
  g.lever_i = radius_i - g.overlap * T(0.5);
  g.lever_j = radius_j - g.overlap * T(0.5);
  g.lever = lever == Lever::EffectiveDiameter ? g.d_ij : g.d_ij * T(0.5);
  return g;
}

template <class T>
struct RelativeVelocities {
  lanes::Vec3<T> relative;  // v_i - v_j
  T normal;                 // v_n of N7
  lanes::Vec3<T> sliding, rolling, torsion;  // K2, K3, K4
};

template <class T>
SWELL_INLINE RelativeVelocities<T> relative_velocities(const Geometry<T>& g, const BodyLanes<T>& i, const BodyLanes<T>& j) {
  using lanes::cross;
  using lanes::dot;
  RelativeVelocities<T> v;
  const lanes::Vec3<T>& n = g.normal;
  v.relative = i.velocity - j.velocity;
  v.normal = dot(v.relative, n);
  const lanes::Vec3<T> contact =
      v.relative + g.lever_i * cross(n, i.angular_velocity) + g.lever_j * cross(n, j.angular_velocity);  // K1
  v.sliding = contact - n * dot(n, contact);                                                           // K2
  const lanes::Vec3<T> dw = i.angular_velocity - j.angular_velocity;
  v.rolling = -g.lever * cross(n, dw);       // K3
  v.torsion = g.lever * dot(n, dw) * n;      // K4
  return v;
}

}  // namespace swell::kernels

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
  T distance, overlap, d_ij, inverse_d_ij, lever_i, lever_j, lever;  // lever = L
  lanes::Vec3<T> normal;
};

// inverse_radii = 1 / ((a_i + a_j) a_i a_j) (Reciprocals::radii).
template <class T>
SWELL_INLINE Geometry<T> contact_geometry(const lanes::Vec3<T>& branch, const T& radius_i, const T& radius_j,
                                          const T& inverse_radii, Lever lever) {
  Geometry<T> g;
  // d_ij = 2 a_i a_j / (a_i + a_j) and its inverse from the reciprocal of the radii alone, so
  // that they (and the normal law's stiffness, which needs them) do not wait for the distance.
  // The normal as r |r| / |r|^2: the division waits for |r|^2 only and runs alongside the
  // square root, not after it (the steps 1.01-1.04 times as fast, docs/benchmarks.md,
  // "Twenty-sixth session"). Halving is by multiplication (exact).
  const T sum = radius_i + radius_j, product = radius_i * radius_j;
  g.d_ij = T(2.0) * product * (product * inverse_radii);
  g.inverse_d_ij = T(0.5) * sum * (sum * inverse_radii);
  const T squared = lanes::squared_norm(branch);
  g.distance = lanes::sqrt(squared);
  g.overlap = sum - g.distance;
  g.normal = branch * (g.distance * (T(1.0) / squared));
  g.lever_i = lanes::fnma(g.overlap, T(0.5), radius_i);  // the halving is exact: fused or not alike
  g.lever_j = lanes::fnma(g.overlap, T(0.5), radius_j);
  g.lever = lever == Lever::EffectiveDiameter ? g.d_ij : g.d_ij * T(0.5);
  return g;
}

template <class T>
struct RelativeVelocities {
  lanes::Vec3<T> relative;  // v_i - v_j
  T normal;                 // v_n of N7
  lanes::Vec3<T> sliding, rolling;  // K2, K3
  T spin;                   // K4 as a scalar: v_o = spin n
};

// K1-K4, arranged for fewer multiplications than the literal formulas (the reference keeps
// those); each rearrangement is exact in real arithmetic and differs by round-off only:
//  - a_i' (n x w_i) + a_j' (n x w_j) = n x (a_i' w_i + a_j' w_j);
//  - n . v_c = n . v_ij, as the rotational part of v_c is normal to n, so v_t = v_c - v_n n;
//  - v_o = L (n . (w_i - w_j)) n is carried as its length along n.
template <class T>
SWELL_INLINE RelativeVelocities<T> relative_velocities(const Geometry<T>& g, const BodyLanes<T>& i, const BodyLanes<T>& j) {
  using lanes::cross;
  using lanes::dot;
  RelativeVelocities<T> v;
  const lanes::Vec3<T>& n = g.normal;
  v.relative = i.velocity - j.velocity;
  v.normal = dot(v.relative, n);
  const lanes::Vec3<T> arms = lanes::fma(g.lever_i, i.angular_velocity, g.lever_j * j.angular_velocity);
  const lanes::Vec3<T> contact = v.relative + cross(n, arms);  // K1
  v.sliding = lanes::fnma(v.normal, n, contact);               // K2
  const lanes::Vec3<T> dw = i.angular_velocity - j.angular_velocity;
  v.rolling = -g.lever * cross(n, dw);  // K3
  v.spin = g.lever * dot(n, dw);        // K4
  return v;
}

}  // namespace swell::kernels

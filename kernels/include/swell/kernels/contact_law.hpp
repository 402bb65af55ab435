#pragma once
// The whole contact law for any lane type, composed in a fixed order: geometry, normal force,
// Coulomb scale, sliding, rolling, torsion, torques (model.md sections 1-2). Lanes that do not
// touch get zero output and a reset history (N8).
#include "swell/kernels/geometry.hpp"
#include "swell/kernels/normal.hpp"
#include "swell/kernels/params.hpp"
#include "swell/kernels/reciprocals.hpp"
#include "swell/kernels/tangential.hpp"

namespace swell::kernels {

template <class T>
struct HistoryLanes {
  T max_overlap;
  lanes::Vec3<T> sliding, rolling, torsion;
};

template <class T>
struct ContactLanes {
  T overlap, normal_force;
  lanes::Vec3<T> force_i, torque_i, torque_j;
  decltype(T() < T()) touching, sliding, rolling_limit, torsion_limit, adhesive;
};

template <class T>
SWELL_INLINE ContactLanes<T> contact_law(const lanes::Vec3<T>& branch, const BodyLanes<T>& bi, const BodyLanes<T>& bj,
                            HistoryLanes<T>& h, const ContactParams& params, const LawConstants& c, const T& dt) {
  using lanes::cross;
  using lanes::select;
  using V = lanes::Vec3<T>;
  const T sum = bi.radius + bj.radius, product = bi.radius * bj.radius;
  const T plastic = plastic_stiffness(h.max_overlap, sum, product, c.normal, c.range);
  const Reciprocals<T> inverse = reciprocals(sum * product, plastic, spring_length_product(h.sliding, h.rolling));
  const Geometry<T> g = contact_geometry(branch, bi.radius, bj.radius, inverse.radii, params.lever);
  const RelativeVelocities<T> v = relative_velocities(g, bi, bj);
  const V& n = g.normal;
  ContactLanes<T> r;
  r.overlap = g.overlap;
  r.touching = g.overlap > T(0.0);

  T max_overlap = h.max_overlap;
  const T k1_over_k2 = T(c.normal.two_k1) * product * inverse.plastic;
  const T f_n = normal_force(g.overlap, g.d_ij, g.inverse_d_ij, v.normal, max_overlap, k1_over_k2, c.normal, c.range);
  const T coulomb = params.coulomb == CoulombNormalForce::AdhesionCorrected
                        ? lanes::max(T(0.0), f_n + T(c.normal.kc) * g.overlap)
                        : lanes::abs(f_n);  // S3

  V sliding = h.sliding, rolling = h.rolling;
  rotate_tangential(sliding, rolling, n, inverse.lengths);
  sliding = lanes::fma(dt, v.sliding, sliding);
  ModeLanes<T> slide = trial_force(sliding, v.sliding, c.sliding, coulomb);
  rolling = lanes::fma(dt, v.rolling, rolling);
  ModeLanes<T> roll = trial_force(rolling, v.rolling, c.rolling, coulomb);
  T twist_length = integrate_torsion(h.torsion, n, v.spin, dt);
  AxialLanes<T> twist = axial_trial_force(twist_length, v.spin, c.torsion, coulomb);
  // S6 behind one test of all three modes: a batch whose springs all stick, the common case,
  // runs straight on. Behind a test per mode, the compiler stored each trial force in two stack
  // slots before the test and loaded it back after: 42 accesses to 512-bit stack slots in the
  // AVX-512 loop against 32 now (docs/benchmarks.md, "Twenty-second session").
  if (!lanes::none(lanes::either(lanes::either(slide.at_limit, roll.at_limit), twist.at_limit))) {
    if (!lanes::none(slide.at_limit)) coulomb_limit(slide, sliding, v.sliding, c.sliding, coulomb);
    if (!lanes::none(roll.at_limit)) coulomb_limit(roll, rolling, v.rolling, c.rolling, coulomb);
    if (!lanes::none(twist.at_limit)) axial_coulomb_limit(twist, twist_length, v.spin, c.torsion, coulomb);
  }
  const V torsion = n * twist_length;

  const V force = lanes::fma(f_n, n, slide.force);  // N7, Q1
  // Q2-Q4: the rolling and torsion torques are common to both bodies with opposite signs.
  const V slide_arm = cross(n, slide.force);
  const V common = g.lever * lanes::fma(twist.force, n, cross(n, roll.force));
  const V torque_i = lanes::fnma(g.lever_i, slide_arm, common);
  const V torque_j = lanes::fnms(g.lever_j, slide_arm, common);

  const T zero(0.0);
  const V zero3{zero, zero, zero};
  r.normal_force = select(r.touching, f_n, zero);
  r.force_i = select(r.touching, force, zero3);
  r.torque_i = select(r.touching, torque_i, zero3);
  r.torque_j = select(r.touching, torque_j, zero3);
  h.max_overlap = select(r.touching, max_overlap, zero);  // N8: history ends with the contact
  h.sliding = select(r.touching, sliding, zero3);
  h.rolling = select(r.touching, rolling, zero3);
  h.torsion = select(r.touching, torsion, zero3);
  r.sliding = lanes::both(r.touching, slide.at_limit);
  r.rolling_limit = lanes::both(r.touching, roll.at_limit);
  r.torsion_limit = lanes::both(r.touching, twist.at_limit);
  r.adhesive = lanes::both(r.touching, f_n < zero);
  return r;
}

}  // namespace swell::kernels

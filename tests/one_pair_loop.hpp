#pragma once
// One pair through the array form of the reference law (reference::contact_loop): the test
// helper for checks that need positions (periodic images, translations) rather than a branch.
#include <cstdint>

#include "swell/kernels/reference.hpp"

namespace swell::testing {

struct OnePairResult {
  kernels::reference::Vec3 force_i, torque_i, torque_j;
  double normal_force = 0.0, overlap = 0.0;
  std::uint8_t flags = 0;
  kernels::reference::History history;  // after the call
};

inline OnePairResult contact_loop_one_pair(const kernels::reference::Vec3& ri, const kernels::reference::Vec3& rj,
                                           const kernels::reference::Body& bi, const kernels::reference::Body& bj,
                                           const kernels::reference::History& h, double box_length,
                                           const kernels::ContactParams& params, double dt) {
  double x[2] = {ri.x(), rj.x()}, y[2] = {ri.y(), rj.y()}, z[2] = {ri.z(), rj.z()};
  double vx[2] = {bi.velocity.x(), bj.velocity.x()}, vy[2] = {bi.velocity.y(), bj.velocity.y()},
         vz[2] = {bi.velocity.z(), bj.velocity.z()};
  double wx[2] = {bi.angular_velocity.x(), bj.angular_velocity.x()},
         wy[2] = {bi.angular_velocity.y(), bj.angular_velocity.y()},
         wz[2] = {bi.angular_velocity.z(), bj.angular_velocity.z()};
  double radius[2] = {bi.radius, bj.radius};
  std::int32_t pi[1] = {0}, pj[1] = {1};
  double mo = h.max_overlap, sx = h.sliding_spring.x(), sy = h.sliding_spring.y(), sz = h.sliding_spring.z(),
         rx = h.rolling_spring.x(), ry = h.rolling_spring.y(), rz = h.rolling_spring.z(), ox = h.torsion_spring.x(),
         oy = h.torsion_spring.y(), oz = h.torsion_spring.z();
  double fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, fn, ov;
  std::uint8_t flags;
  // One pair, pair 0: its slot in every blocked field is 0 (kernels::blocked_slot), so one
  // double a field is a blocked view of it.
  kernels::reference::contact_loop({x, y, z, vx, vy, vz, wx, wy, wz, radius}, {pi, pj},
                                   {&mo, &sx, &sy, &sz, &rx, &ry, &rz, &ox, &oy, &oz},
                                   {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &fn, &ov, &flags}, 0, 1,
                                   box_length, params, dt);
  OnePairResult r;
  r.force_i = {fx, fy, fz};
  r.torque_i = {tix, tiy, tiz};
  r.torque_j = {tjx, tjy, tjz};
  r.normal_force = fn;
  r.overlap = ov;
  r.flags = flags;
  r.history.max_overlap = mo;
  r.history.sliding_spring = {sx, sy, sz};
  r.history.rolling_spring = {rx, ry, rz};
  r.history.torsion_spring = {ox, oy, oz};
  return r;
}

}  // namespace swell::testing

// model.md, equation by equation. Labels in comments are those of model.md.
#include <algorithm>
#include <cmath>

#include "swell/kernels/reference.hpp"

namespace swell::kernels::reference {
namespace {

// S1 for sliding and rolling: project onto the tangent plane, keep the length.
Vec3 rotate_tangential(const Vec3& spring, const Vec3& n) {
  const double length = spring.norm();
  Vec3 projected = spring - n * n.dot(spring);
  const double projected_length = projected.norm();
  if (length == 0.0 || projected_length == 0.0) return Vec3::Zero();
  return projected * (length / projected_length);
}

struct ModeResult {
  Vec3 force = Vec3::Zero();
  bool at_limit = false;
};

// S4-S6: trial force, static or dynamic Coulomb limit (the spring is already integrated).
ModeResult spring_dashpot_coulomb(Vec3& spring, const Vec3& velocity, const TangentialParams& p,
                                  double coulomb_normal_force) {
  ModeResult r;
  const Vec3 trial = -p.k * spring - p.gamma * velocity;  // S4
  if (trial.norm() <= p.mu_static * coulomb_normal_force) {  // S5
    r.force = trial;
  } else {  // S6
    r.force = p.mu_dynamic * coulomb_normal_force * trial / trial.norm();
    spring = -(r.force + p.gamma * velocity) / p.k;
    r.at_limit = true;
  }
  return r;
}

}  // namespace

Result contact(const Body& bi, const Body& bj, const Vec3& branch, History& h,
               const ContactParams& params, double dt) {
  Result r;
  const double distance = branch.norm();
  r.overlap = bi.radius + bj.radius - distance;
  if (!(r.overlap > 0.0)) {  // N8: the contact and its history end
    h = History{};
    r.flags = kApartZeroed;
    return r;
  }
  r.touching = true;
  const Vec3 n = branch / distance;
  const double delta = r.overlap;
  const NormalParams& np = params.normal;

  // Geometry (section 0).
  const double d_ij = 2.0 * bi.radius * bj.radius / (bi.radius + bj.radius);
  const double lever_i = bi.radius - delta / 2.0;
  const double lever_j = bj.radius - delta / 2.0;
  const double L = params.lever == Lever::EffectiveDiameter ? d_ij : d_ij / 2.0;

  // Normal elastic-plastic-adhesive force, N1-N6.
  double f_el;
  if (np.k1 == np.k2_hat) {
    f_el = np.k1 * delta;  // N1: plain linear spring
  } else {
    const double delta_star = np.k2_hat / (np.k2_hat - np.k1) * np.phi_f * d_ij;  // N1
    if (delta > h.max_overlap) h.max_overlap = std::min(delta, delta_star);      // N2
    const double k2 = np.k1 + (np.k2_hat - np.k1) * h.max_overlap / delta_star;  // N3
    const double delta0 = (1.0 - np.k1 / k2) * h.max_overlap;                    // N4
    f_el = k2 * (delta - delta0);                                                // N5
    if (f_el < -np.kc * delta && k2 != np.k1) {                                  // N6
      h.max_overlap = (k2 + np.kc) / (k2 - np.k1) * delta;
      f_el = -np.kc * delta;
    }
  }
  // N7
  const Vec3 relative_velocity = bi.velocity - bj.velocity;
  const double v_n = relative_velocity.dot(n);
  const double f_n = f_el - np.gamma * v_n;
  r.normal_force = f_n;

  // K1-K4
  const Vec3 v_c = relative_velocity + lever_i * n.cross(bi.angular_velocity) +
                   lever_j * n.cross(bj.angular_velocity);
  r.sliding_velocity = v_c - n * n.dot(v_c);
  const Vec3 dw = bi.angular_velocity - bj.angular_velocity;
  r.rolling_velocity = -L * n.cross(dw);
  r.torsion_velocity = L * n.dot(dw) * n;

  // S3
  const double F_N = params.coulomb == CoulombNormalForce::AdhesionCorrected
                         ? std::max(0.0, f_n + np.kc * delta)
                         : std::abs(f_n);
  r.coulomb_normal_force = F_N;

  // S1 (rotate into the current frame) and S2 (integrate), then S4-S6, for each mode.
  h.sliding_spring = rotate_tangential(h.sliding_spring, n) + r.sliding_velocity * dt;
  const ModeResult slide =
      spring_dashpot_coulomb(h.sliding_spring, r.sliding_velocity, params.sliding, F_N);
  h.rolling_spring = rotate_tangential(h.rolling_spring, n) + r.rolling_velocity * dt;
  const ModeResult roll =
      spring_dashpot_coulomb(h.rolling_spring, r.rolling_velocity, params.rolling, F_N);
  // Torsion: S1 keeps the part along n; S2 projects onto n again after integrating.
  h.torsion_spring = n * n.dot(n * n.dot(h.torsion_spring) + r.torsion_velocity * dt);
  const ModeResult twist =
      spring_dashpot_coulomb(h.torsion_spring, r.torsion_velocity, params.torsion, F_N);

  r.sliding_force = slide.force;
  r.rolling_force = roll.force;
  r.torsion_force = twist.force;
  r.sliding = slide.at_limit;
  r.rolling_limit = roll.at_limit;
  r.torsion_limit = twist.at_limit;

  // N7 force, Q1-Q3 torques.
  r.force_i = f_n * n + slide.force;
  r.torque_i = -lever_i * n.cross(slide.force) + L * n.cross(roll.force) + L * twist.force;
  r.torque_j = -lever_j * n.cross(slide.force) - L * n.cross(roll.force) - L * twist.force;

  r.flags = kTouching | (r.sliding ? kSliding : 0) | (r.rolling_limit ? kRollingLimit : 0) |
            (r.torsion_limit ? kTorsionLimit : 0) | (f_n < 0.0 ? kAdhesive : 0);
  return r;
}

Eigen::Matrix3d stress_contribution(const Vec3& branch, const Vec3& force_i) {
  return branch * force_i.transpose();
}

namespace {
Vec3 minimum_image(Vec3 d, double box_length) {
  for (int c = 0; c < 3; ++c) d[c] -= box_length * std::nearbyint(d[c] / box_length);
  return d;
}
Vec3 load(const double* x, const double* y, const double* z, std::size_t k) {
  return Vec3(x[k], y[k], z[k]);
}
void store(const Vec3& v, double* x, double* y, double* z, std::size_t k) {
  x[k] = v.x();
  y[k] = v.y();
  z[k] = v.z();
}
}  // namespace

void contact_loop(const ParticleView& p, const PairView& pairs, const HistoryView& hv,
                  const PairResultView& out, std::size_t begin, std::size_t end,
                  double box_length, const ContactParams& params, double dt) {
  for (std::size_t k = begin; k < end; ++k) {
    const std::size_t i = static_cast<std::size_t>(pairs.i[k]);
    const std::size_t j = static_cast<std::size_t>(pairs.j[k]);
    const Vec3 branch = minimum_image(load(p.x, p.y, p.z, i) - load(p.x, p.y, p.z, j), box_length);
    const Body bi{load(p.vx, p.vy, p.vz, i), load(p.wx, p.wy, p.wz, i), p.radius[i]};
    const Body bj{load(p.vx, p.vy, p.vz, j), load(p.wx, p.wy, p.wz, j), p.radius[j]};
    const std::size_t b = blocked_slot(k);  // the history and the forces are blocked (arrays.hpp)
    History h{hv.max_overlap[b], load(hv.slide_x, hv.slide_y, hv.slide_z, b),
              load(hv.roll_x, hv.roll_y, hv.roll_z, b),
              load(hv.twist_x, hv.twist_y, hv.twist_z, b)};
    const Result r = contact(bi, bj, branch, h, params, dt);
    hv.max_overlap[b] = h.max_overlap;
    store(h.sliding_spring, hv.slide_x, hv.slide_y, hv.slide_z, b);
    store(h.rolling_spring, hv.roll_x, hv.roll_y, hv.roll_z, b);
    store(h.torsion_spring, hv.twist_x, hv.twist_y, hv.twist_z, b);
    store(r.force_i, out.fx, out.fy, out.fz, b);
    store(r.torque_i, out.tix, out.tiy, out.tiz, b);
    store(r.torque_j, out.tjx, out.tjy, out.tjz, b);
    out.normal_force[b] = r.normal_force;
    out.overlap[k] = r.overlap;
    out.flags[k] = r.flags;
  }
}

namespace {
void add_stress(const ParticleView& p, const PairView& pairs, const PairResultView& res, std::size_t k,
                double box_length, double* sum9) {
  if (!(res.flags[k] & kTouching)) return;
  const std::size_t i = static_cast<std::size_t>(pairs.i[k]);
  const std::size_t j = static_cast<std::size_t>(pairs.j[k]);
  const Vec3 branch = minimum_image(load(p.x, p.y, p.z, i) - load(p.x, p.y, p.z, j), box_length);
  const Eigen::Matrix3d s = stress_contribution(branch, load(res.fx, res.fy, res.fz, blocked_slot(k)));
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) sum9[3 * a + b] += s(a, b);
}
}  // namespace

void stress_sum(const ParticleView& p, const PairView& pairs, const PairResultView& res,
                std::size_t begin, std::size_t end, double box_length, double* sum9) {
  for (std::size_t k = begin; k < end; ++k) add_stress(p, pairs, res, k, box_length, sum9);
}

void stress_sum_listed(const ParticleView& p, const PairView& pairs, const PairResultView& res,
                       const std::int32_t* list, std::size_t count, double box_length, double* sum9) {
  for (std::size_t t = 0; t < count; ++t) add_stress(p, pairs, res, static_cast<std::size_t>(list[t]), box_length, sum9);
}

}  // namespace swell::kernels::reference

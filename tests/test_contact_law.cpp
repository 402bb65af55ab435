// The contact law (model.md sections 1-3) on the plain scalar reference,
// swell::kernels::reference::contact, against the analytic checks A1-A12 of model.md section 8,
// the identities Q1-Q4, Newton's third law, angular momentum balance, frame invariance and the
// delta -> 0+ limit. Where a two-body problem is integrated, it is integrated here with velocity
// Verlet as in I1: half kick, drift, force with the half-step velocities, half kick.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "one_pair_loop.hpp"
#include "swell/kernels/params.hpp"
#include "swell/kernels/reference.hpp"

namespace {

namespace ref = swell::kernels::reference;
using ref::Vec3;
using swell::kernels::ContactParams;
using swell::kernels::CoulombNormalForce;
using swell::kernels::Lever;
using swell::kernels::TangentialParams;

constexpr double kPi = 3.14159265358979323846;
constexpr double kEps = std::numeric_limits<double>::epsilon();

double sphere_mass(double density, double radius) { return density * 4.0 / 3.0 * kPi * radius * radius * radius; }

// The parameters of the study (model.md section 6) for the normal law; every test states what
// it changes.
ContactParams study_params() {
  ContactParams p;
  p.normal.k2_hat = 100.0;
  p.normal.k1 = 20.0;
  p.normal.kc = 100.0;
  p.normal.phi_f = 0.05;
  p.normal.gamma = 2e-4;
  for (TangentialParams* m : {&p.sliding, &p.rolling, &p.torsion}) {
    m->k = 20.0;
    m->gamma = 5e-5;
  }
  p.sliding.mu_static = p.sliding.mu_dynamic = 1.0;
  p.rolling.mu_static = p.rolling.mu_dynamic = 0.1;
  p.torsion.mu_static = p.torsion.mu_dynamic = 0.1;
  return p;
}

double delta_star(const ContactParams& p, double d_ij) {  // N1
  return p.normal.k2_hat / (p.normal.k2_hat - p.normal.k1) * p.normal.phi_f * d_ij;
}
double k2_of(const ContactParams& p, double d_ij, double max_overlap) {  // N3
  return p.normal.k1 + (p.normal.k2_hat - p.normal.k1) * max_overlap / delta_star(p, d_ij);
}

// ---------------------------------------------------------------------------------------------
// A two-body problem integrated with velocity Verlet (I1) around reference::contact.

struct TwoBodies {
  std::array<Vec3, 2> x{Vec3::Zero(), Vec3::Zero()}, v{Vec3::Zero(), Vec3::Zero()}, w{Vec3::Zero(), Vec3::Zero()};
  std::array<double, 2> radius{}, mass{}, inertia{};
  ref::History history;
  ref::Result result;
  Vec3 force = Vec3::Zero();  // contact force on 0 (on 1: minus this)
  Vec3 torque0 = Vec3::Zero(), torque1 = Vec3::Zero();
  double time = 0.0;
};

TwoBodies two_bodies(double a0, double a1, double density) {
  TwoBodies s;
  s.radius = {a0, a1};
  for (int k = 0; k < 2; ++k) {
    s.mass[k] = sphere_mass(density, s.radius[k]);
    s.inertia[k] = 0.4 * s.mass[k] * s.radius[k] * s.radius[k];
  }
  return s;
}

void half_kick(TwoBodies& s, double dt) {
  s.v[0] += s.force / s.mass[0] * (0.5 * dt);
  s.v[1] -= s.force / s.mass[1] * (0.5 * dt);
  s.w[0] += s.torque0 / s.inertia[0] * (0.5 * dt);
  s.w[1] += s.torque1 / s.inertia[1] * (0.5 * dt);
}

void evaluate(TwoBodies& s, const ContactParams& p, double dt) {
  s.result = ref::contact(ref::Body{s.v[0], s.w[0], s.radius[0]}, ref::Body{s.v[1], s.w[1], s.radius[1]},
                          s.x[0] - s.x[1], s.history, p, dt);
  s.force = s.result.force_i;
  s.torque0 = s.result.torque_i;
  s.torque1 = s.result.torque_j;
}

void verlet_step(TwoBodies& s, const ContactParams& p, double dt) {
  half_kick(s, dt);
  s.x[0] += s.v[0] * dt;
  s.x[1] += s.v[1] * dt;
  evaluate(s, p, dt);
  half_kick(s, dt);
  s.time += dt;
}

// Head-on collision of two equal spheres of radius a, density 2000, starting just touching at
// t = 0 with approach speed u (relative normal velocity -u), integrated until they separate.
struct Collision {
  bool separated = false;
  double restitution = 0.0;   // -(relative normal velocity after) / (before)
  double duration = 0.0;      // contact time, the end interpolated linearly in the overlap
  double max_overlap = 0.0;   // largest delta_max of the contact (N2)
  std::int64_t steps = 0;
};

Collision collide(const ContactParams& p, double a, double u, double dt, std::int64_t max_steps) {
  TwoBodies s = two_bodies(a, a, 2000.0);
  s.x[1] = Vec3(2.0 * a, 0.0, 0.0);
  s.v[0] = Vec3(0.5 * u, 0.0, 0.0);
  s.v[1] = Vec3(-0.5 * u, 0.0, 0.0);
  Collision c;
  double previous_overlap = 0.0;
  for (std::int64_t n = 1; n <= max_steps; ++n) {
    const double t_before = s.time;
    verlet_step(s, p, dt);
    c.steps = n;
    if (!s.result.touching) {
      c.separated = true;
      c.duration = t_before + dt * previous_overlap / (previous_overlap - s.result.overlap);
      c.restitution = -(s.v[0].x() - s.v[1].x()) / u;
      return c;
    }
    c.max_overlap = std::max(c.max_overlap, s.history.max_overlap);
    previous_overlap = s.result.overlap;
  }
  return c;
}

double reduced_mass(double a) { return 0.5 * sphere_mass(2000.0, a); }

// ---------------------------------------------------------------------------------------------
// A1: plain linear spring-dashpot (k1 = k2_hat, kc = 0) against D1.

TEST(LinearSpringDashpot, RestitutionAndDurationMatchD1) {
  const double a = 1e-3, m_ij = reduced_mass(a);
  for (const double gamma : {2e-4, 1e-2}) {
    ContactParams p = study_params();
    p.normal.k1 = p.normal.k2_hat;
    p.normal.kc = 0.0;
    p.normal.gamma = gamma;
    const double eta = gamma / (2.0 * m_ij);
    const double w0 = std::sqrt(p.normal.k2_hat / m_ij - eta * eta);
    const double t_c = kPi / w0;
    const double e_n = std::exp(-eta * t_c);
    const double dt = t_c / 10000.0;
    const Collision c = collide(p, a, 0.1, dt, 20000);
    ASSERT_TRUE(c.separated) << "gamma " << gamma;
    // The dashpot force jumps by gamma*u where the contact starts and ends, and velocity Verlet
    // takes a trapezoidal impulse over the step in which it does: each end is off by up to
    // gamma u dt / 2 in impulse, i.e. eta*dt relative in the speed. The smooth part of the
    // motion adds O((w0 dt)^2) = 1e-7. Allow both ends fully: 2 eta dt + 10 (w0 dt)^2.
    const double tolerance = 2.0 * eta * dt + 10.0 * (w0 * dt) * (w0 * dt);
    EXPECT_NEAR(c.restitution, e_n, tolerance * e_n) << "gamma " << gamma;
    // Contact duration: the start is exact (t = 0), the end is interpolated linearly inside a
    // step; allow one step.
    EXPECT_NEAR(c.duration, t_c, dt) << "gamma " << gamma;
    EXPECT_EQ(c.max_overlap, 0.0) << "k1 == k2_hat skips N2-N6: no plastic history";
  }
}

TEST(LinearSpringDashpot, ForceIsSpringPlusDashpot) {
  ContactParams p = study_params();
  p.normal.k1 = p.normal.k2_hat;
  p.normal.kc = 0.0;
  const double a = 1e-3, delta = 2e-5, v_n = -0.03;
  ref::History h;
  const ref::Result r = ref::contact(ref::Body{Vec3(v_n, 0, 0), Vec3::Zero(), a}, ref::Body{Vec3::Zero(), Vec3::Zero(), a},
                                     Vec3(2 * a - delta, 0, 0), h, p, 1e-6);
  EXPECT_NEAR(r.normal_force, p.normal.k2_hat * delta - p.normal.gamma * v_n, 1e-12 * p.normal.k2_hat * delta);
}

// ---------------------------------------------------------------------------------------------
// A2, A3, A4: the hysteretic spring without damping.

ContactParams undamped_hysteretic(double kc) {
  ContactParams p = study_params();
  p.normal.gamma = 0.0;
  p.normal.kc = kc;
  return p;
}

// Without a dashpot the force is continuous along the whole loop (kinks only at delta_max,
// delta_0 or delta_min and at the end), so velocity Verlet is second order: the error of the
// turning point and of the outgoing speed is O((w dt)^2) with w = sqrt(k2_hat/m_ij) the stiffest
// branch. With dt = t_c/2000, (w dt)^2 = (pi/2000)^2 = 2.5e-6; we allow four times that, 1e-5
// relative.
constexpr double kHystereticTolerance = 1e-5;

double hysteretic_dt(const ContactParams& p, double a) {
  return kPi * std::sqrt(reduced_mass(a) / p.normal.k2_hat) / 2000.0;
}

TEST(HystereticLoop, MaxOverlapAndRestitutionMatchA3) {
  const ContactParams p = undamped_hysteretic(0.0);
  const double a = 1e-3, m_ij = reduced_mass(a), d_ij = a;
  const double u_star = delta_star(p, d_ij) * std::sqrt(p.normal.k1 / m_ij);  // reaches delta* on the k1 line
  for (const double fraction : {0.1, 0.3, 0.6, 0.95}) {
    const double u = fraction * u_star;
    const Collision c = collide(p, a, u, hysteretic_dt(p, a), 200000);
    ASSERT_TRUE(c.separated);
    const double delta_max = u * std::sqrt(m_ij / p.normal.k1);
    EXPECT_NEAR(c.max_overlap, delta_max, kHystereticTolerance * delta_max) << "u/u* = " << fraction;
    const double e_n = std::sqrt(p.normal.k1 / k2_of(p, d_ij, delta_max));
    EXPECT_NEAR(c.restitution, e_n, kHystereticTolerance * e_n) << "u/u* = " << fraction;
  }
}

TEST(HystereticLoop, RestitutionMatchesSqrtK1OverK2) {
  // A2: an impact that brings delta_max to delta* (k2 = k2_hat) has e_n = sqrt(k1/k2_hat).
  const ContactParams p = undamped_hysteretic(0.0);
  const double a = 1e-3, m_ij = reduced_mass(a);
  const double u_star = delta_star(p, a) * std::sqrt(p.normal.k1 / m_ij);
  const Collision c = collide(p, a, u_star, hysteretic_dt(p, a), 200000);
  ASSERT_TRUE(c.separated);
  EXPECT_NEAR(c.max_overlap, delta_star(p, a), kHystereticTolerance * delta_star(p, a));
  const double e_n = std::sqrt(p.normal.k1 / p.normal.k2_hat);
  EXPECT_NEAR(c.restitution, e_n, kHystereticTolerance * e_n);
}

TEST(HystereticLoop, BeyondDeltaStarTheLimitBranchIsReversible) {
  // N5 above delta*: k2_hat (delta - phi_f d) is elastic, so the energy lost is that of the loop
  // up to delta* only, k1 delta* delta0 / 2 with delta0 = phi_f d, whatever the impact speed:
  // e_n^2 = 1 - k1 delta* delta0 / (m_ij u^2). delta_max stays at delta* (N2).
  const ContactParams p = undamped_hysteretic(0.0);
  const double a = 1e-3, m_ij = reduced_mass(a), ds = delta_star(p, a), delta0 = p.normal.phi_f * a;
  const double u_star = ds * std::sqrt(p.normal.k1 / m_ij);
  for (const double factor : {1.5, 3.0}) {
    const double u = factor * u_star;
    const Collision c = collide(p, a, u, hysteretic_dt(p, a), 200000);
    ASSERT_TRUE(c.separated);
    EXPECT_DOUBLE_EQ(c.max_overlap, ds);
    const double e_n = std::sqrt(1.0 - p.normal.k1 * ds * delta0 / (m_ij * u * u));
    EXPECT_NEAR(c.restitution, e_n, kHystereticTolerance * e_n) << "u/u* = " << factor;
  }
}

TEST(HystereticLoop, AdhesiveRestitutionMatchesA4) {
  const ContactParams p = undamped_hysteretic(100.0);
  const double a = 1e-3, m_ij = reduced_mass(a), ds = delta_star(p, a);
  const double k1 = p.normal.k1, kc = p.normal.kc;
  // The paper's threshold: e_n = 0 at k2 = 44, i.e. delta_max = 0.3 delta*.
  {
    const double k2 = 44.0;
    EXPECT_NEAR(k1 / k2 - kc * (k2 - k1) * (k2 - k1) / (k1 * k2 * (k2 + kc)), 0.0, 1e-15);
    EXPECT_DOUBLE_EQ(k2_of(p, a, 0.3 * ds), 44.0);
  }
  for (const double ratio : {0.1, 0.15, 0.25}) {  // delta_max / delta*: rebounds
    const double delta_max = ratio * ds;
    const double u = delta_max * std::sqrt(k1 / m_ij);
    const double k2 = k2_of(p, a, delta_max);
    const double e2 = k1 / k2 - kc * (k2 - k1) * (k2 - k1) / (k1 * k2 * (k2 + kc));
    ASSERT_GT(e2, 0.0);
    const Collision c = collide(p, a, u, hysteretic_dt(p, a), 400000);
    ASSERT_TRUE(c.separated) << "ratio " << ratio;
    EXPECT_NEAR(c.max_overlap, delta_max, kHystereticTolerance * delta_max);
    EXPECT_NEAR(c.restitution, std::sqrt(e2), kHystereticTolerance * std::sqrt(e2)) << "ratio " << ratio;
  }
}

TEST(HystereticLoop, PairSticksWhenA4RestitutionIsNotPositive) {
  const ContactParams p = undamped_hysteretic(100.0);
  const double a = 1e-3, m_ij = reduced_mass(a), ds = delta_star(p, a);
  const double t_c = kPi * std::sqrt(m_ij / p.normal.k1);  // slowest branch
  for (const double ratio : {0.4, 0.8}) {
    const double delta_max = ratio * ds;
    const double k2 = k2_of(p, a, delta_max);
    const double e2 = p.normal.k1 / k2 - p.normal.kc * (k2 - p.normal.k1) * (k2 - p.normal.k1) /
                                            (p.normal.k1 * k2 * (k2 + p.normal.kc));
    ASSERT_LE(e2, 0.0);
    const double u = delta_max * std::sqrt(p.normal.k1 / m_ij);
    const double dt = hysteretic_dt(p, a);
    const auto steps = static_cast<std::int64_t>(20.0 * t_c / dt);  // 20 contact durations
    const Collision c = collide(p, a, u, dt, steps);
    EXPECT_FALSE(c.separated) << "ratio " << ratio << ": separated after " << c.steps << " steps";
    EXPECT_NEAR(c.max_overlap, delta_max, kHystereticTolerance * delta_max);
  }
}

// ---------------------------------------------------------------------------------------------
// A5 and the branches of N2-N6, driving the overlap quasi-statically (zero velocities, so the
// dashpot is silent).

struct Drive {
  explicit Drive(const ContactParams& p) : params(p) {}
  ContactParams params;
  double a = 1e-3;
  ref::History history;
  ref::Result at(double delta) {
    return ref::contact(ref::Body{Vec3::Zero(), Vec3::Zero(), a}, ref::Body{Vec3::Zero(), Vec3::Zero(), a},
                        Vec3(2.0 * a - delta, 0.0, 0.0), history, params, 1e-6);
  }
};

TEST(HystereticLoop, DissipatedWorkAndPullOffForceMatchA5) {
  Drive drive{undamped_hysteretic(100.0)};
  const ContactParams& p = drive.params;
  const double ds = delta_star(p, drive.a);
  for (const double ratio : {0.3, 0.5, 1.0}) {
    drive.history = ref::History{};
    const double delta_max = ratio * ds;
    const double k2 = k2_of(p, drive.a, delta_max);
    const double delta0 = (1.0 - p.normal.k1 / k2) * delta_max;                      // N4
    const double delta_min = (k2 - p.normal.k1) / (k2 + p.normal.kc) * delta_max;     // A5
    const int M = 100000;  // steps per leg
    const double h = delta_max / M;
    double work = 0.0, previous_delta = 0.0, previous_force = 0.0, min_force = 0.0;
    auto visit = [&](double delta) {
      const ref::Result r = drive.at(delta);
      const double f = r.touching ? r.normal_force : 0.0;
      work += 0.5 * (f + previous_force) * (delta - previous_delta);  // trapezoid of f d(delta)
      min_force = std::min(min_force, f);
      previous_delta = delta;
      previous_force = f;
      return r;
    };
    for (int q = 1; q <= M; ++q) {
      const ref::Result r = visit(q * h);
      ASSERT_NEAR(r.normal_force, p.normal.k1 * q * h, 1e-12 * p.normal.k1 * delta_max) << "loading line k1 delta";
    }
    EXPECT_NEAR(drive.history.max_overlap, delta_max, 1e-12 * delta_max);
    for (int q = M - 1; q >= 0; --q) visit(q * h);
    EXPECT_EQ(drive.history.max_overlap, 0.0) << "N8: history ends at delta = 0";
    // The force is piecewise linear and sampled exactly, so the trapezoid is exact up to the kink
    // at delta_min, O(k h^2): 1e-6 relative is generous.
    const double dissipated = delta0 * (p.normal.k1 * delta_max + p.normal.kc * delta_min) / 2.0;
    EXPECT_NEAR(work, dissipated, 1e-6 * dissipated) << "delta_max/delta* = " << ratio;
    // The minimum over a grid of spacing h misses the kink at delta_min by at most
    // (k2 + kc) h in force.
    EXPECT_NEAR(min_force, -p.normal.kc * delta_min, (k2 + p.normal.kc) * h) << "delta_max/delta* = " << ratio;
  }
}

TEST(NormalLaw, BranchesOfN2ToN6) {
  Drive drive{undamped_hysteretic(100.0)};
  const ContactParams& p = drive.params;
  const double ds = delta_star(p, drive.a), d = drive.a;
  const double tol = 1e-12 * p.normal.k2_hat * ds;
  // Loading line up to delta*, then the reversible limit branch k2_hat (delta - phi_f d).
  EXPECT_NEAR(drive.at(0.5 * ds).normal_force, p.normal.k1 * 0.5 * ds, tol);
  EXPECT_NEAR(drive.at(ds).normal_force, p.normal.k1 * ds, tol);
  EXPECT_NEAR(drive.at(1.5 * ds).normal_force, p.normal.k2_hat * (1.5 * ds - p.normal.phi_f * d), tol);
  EXPECT_EQ(drive.history.max_overlap, ds) << "N2 caps delta_max at delta*";
  EXPECT_NEAR(drive.at(1.2 * ds).normal_force, p.normal.k2_hat * (1.2 * ds - p.normal.phi_f * d), tol);
  EXPECT_NEAR(drive.at(1.5 * ds).normal_force, p.normal.k2_hat * (1.5 * ds - p.normal.phi_f * d), tol);

  // Un/reloading below delta_max with slope k2 (N3-N5), without changing delta_max.
  drive.history = ref::History{};
  const double dm = 0.6 * ds, k2 = k2_of(p, d, dm), delta0 = (1.0 - p.normal.k1 / k2) * dm;
  drive.at(dm);
  for (const double delta : {0.9 * dm, 0.8 * dm, 0.95 * dm, dm})
    EXPECT_NEAR(drive.at(delta).normal_force, k2 * (delta - delta0), tol) << delta / dm;
  // (The overlap a_i + a_j - r carries the round-off of r: ulp(2a) = 4e-19.)
  EXPECT_NEAR(drive.history.max_overlap, dm, 1e-12 * dm);
  // Below delta_min: the adhesive limit -kc delta, and delta_max reset as N6 says.
  const double delta_min = k2 * delta0 / (k2 + p.normal.kc);
  const double delta = 0.5 * delta_min;
  const ref::Result r = drive.at(delta);
  EXPECT_NEAR(r.normal_force, -p.normal.kc * delta, tol);
  EXPECT_NEAR(drive.history.max_overlap, (k2 + p.normal.kc) / (k2 - p.normal.k1) * delta, 1e-12 * dm);
  EXPECT_TRUE(r.flags & swell::kernels::kAdhesive);
  // Reloading from there is elastic with the slope of the reset history (next evaluation, N6).
  const double dm2 = drive.history.max_overlap, k2b = k2_of(p, d, dm2), delta0b = (1.0 - p.normal.k1 / k2b) * dm2;
  const double up = 1.5 * delta;
  EXPECT_NEAR(drive.at(up).normal_force, k2b * (up - delta0b), tol);
}

TEST(NormalLaw, PlasticLimitUsesTheEffectiveDiameterOfUnequalSpheres) {
  // N1: delta* = k2_hat/(k2_hat - k1) phi_f d_ij with d_ij = 2 a_i a_j/(a_i + a_j).
  ContactParams p = undamped_hysteretic(0.0);
  const double ai = 1e-3, aj = 0.4e-3, d_ij = 2 * ai * aj / (ai + aj), ds = delta_star(p, d_ij);
  ref::History h;
  const double delta = 2.0 * ds;
  const ref::Result r = ref::contact(ref::Body{Vec3::Zero(), Vec3::Zero(), ai}, ref::Body{Vec3::Zero(), Vec3::Zero(), aj},
                                     Vec3(0.0, 0.0, ai + aj - delta), h, p, 1e-6);
  EXPECT_NEAR(h.max_overlap, ds, 1e-12 * ds);
  EXPECT_NEAR(r.normal_force, p.normal.k2_hat * (delta - p.normal.phi_f * d_ij), 1e-10 * r.normal_force);
}

// ---------------------------------------------------------------------------------------------
// Tangential modes with the normal geometry held fixed (so F_N is fixed): the contact is driven
// kinematically, the bodies' velocities prescribed.

struct FixedContact {
  explicit FixedContact(const ContactParams& p) : params(p) {}
  ContactParams params;
  double a = 1e-3, delta = 1e-5;
  Vec3 n = Vec3::UnitX();
  ref::History history;
  ref::Result at(const Vec3& vi, const Vec3& wi, const Vec3& vj, const Vec3& wj, double dt) {
    return ref::contact(ref::Body{vi, wi, a}, ref::Body{vj, wj, a}, n * (2.0 * a - delta), history, params, dt);
  }
};

TEST(Coulomb, SlowRampIsElasticThenSlidesAtTheDynamicLimitA8) {
  FixedContact c{study_params()};
  c.params.sliding.mu_static = 0.5;
  c.params.sliding.mu_dynamic = 0.3;
  c.params.sliding.gamma = 0.0;  // a slow ramp: no dashpot
  const double k_t = c.params.sliding.k;
  const double F_N = (c.params.normal.k1 + c.params.normal.kc) * c.delta;  // S3 on the loading line
  const double xi_static = c.params.sliding.mu_static * F_N / k_t;
  const double step = xi_static / 1000.5;  // spring increment per evaluation (not a divisor)
  const double dt = 1e-6, u = step / dt;
  const Vec3 vi(0.0, u, 0.0);
  int n = 0;
  // Elastic: |f_t| = k_t |xi|, xi = n step.
  for (;; ++n) {
    const ref::Result r = c.at(vi, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), dt);
    ASSERT_NEAR(r.coulomb_normal_force, F_N, 1e-12 * F_N);
    const double xi = (n + 1) * step;
    if (k_t * xi > c.params.sliding.mu_static * F_N) {
      // S6: at the dynamic limit, against the motion, spring cut back to mu_d F_N / k_t.
      EXPECT_TRUE(r.sliding);
      EXPECT_NEAR(r.sliding_force.y(), -c.params.sliding.mu_dynamic * F_N, 1e-12 * F_N);
      EXPECT_NEAR(c.history.sliding_spring.y(), c.params.sliding.mu_dynamic * F_N / k_t, 1e-12 * xi_static);
      break;
    }
    ASSERT_FALSE(r.sliding) << n;
    ASSERT_NEAR(r.sliding_force.y(), -k_t * xi, 1e-9 * k_t * xi) << n;
    ASSERT_NEAR(r.sliding_force.norm(), k_t * c.history.sliding_spring.norm(), 1e-12 * F_N);
    ASSERT_LT(n, 2000);
  }
  EXPECT_EQ(n, 1000) << "first slip when k_t xi passes mu_s F_N";
  // With mu_s > mu_d the spring reloads elastically from mu_d F_N and slips again at mu_s F_N
  // (stick-slip): the force never exceeds mu_s F_N.
  double xi = c.history.sliding_spring.y();
  for (int q = 0; q < 3000; ++q) {
    const ref::Result r = c.at(vi, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), dt);
    ASSERT_LE(r.sliding_force.norm(), c.params.sliding.mu_static * F_N * (1 + 1e-12));
    if (r.sliding) {
      ASSERT_GT(k_t * (xi + step), c.params.sliding.mu_static * F_N * (1 - 1e-9));
      ASSERT_NEAR(r.sliding_force.y(), -c.params.sliding.mu_dynamic * F_N, 1e-12 * F_N);
    } else {
      ASSERT_NEAR(r.sliding_force.y(), -k_t * (xi + step), 1e-9 * F_N);
    }
    xi = c.history.sliding_spring.y();
  }
}

TEST(Coulomb, ReversingTheRampUnloadsElasticallyA8) {
  FixedContact c{study_params()};
  c.params.sliding.mu_static = c.params.sliding.mu_dynamic = 0.4;
  c.params.sliding.gamma = 0.0;
  const double k_t = c.params.sliding.k, mu = 0.4;
  const double F_N = (c.params.normal.k1 + c.params.normal.kc) * c.delta;
  const double step = mu * F_N / k_t / 500.25, dt = 1e-6, u = step / dt;
  for (int q = 0; q < 1000; ++q) c.at(Vec3(0, u, 0), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), dt);
  // Sliding at the limit: mu_s = mu_d, the force stays at mu F_N and the spring at mu F_N / k_t.
  ref::Result r = c.at(Vec3(0, u, 0), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), dt);
  ASSERT_TRUE(r.sliding);
  EXPECT_NEAR(r.sliding_force.y(), -mu * F_N, 1e-12 * F_N);
  const double xi_cut = c.history.sliding_spring.y();
  EXPECT_NEAR(xi_cut, mu * F_N / k_t, 1e-12 * xi_cut);
  // Reverse: the spring shortens by one step per evaluation, the force follows -k_t xi down
  // through zero to the opposite limit, where it slides again.
  int q = 1;
  for (; q < 2000; ++q) {
    r = c.at(Vec3(0, -u, 0), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), dt);
    const double xi = xi_cut - q * step;
    if (k_t * std::abs(xi) > mu * F_N) break;
    ASSERT_FALSE(r.sliding) << q;
    ASSERT_NEAR(r.sliding_force.y(), -k_t * xi, 1e-9 * F_N) << q;
  }
  EXPECT_EQ(q, 1001) << "elastic over a spring change of 2 mu F_N / k_t";
  EXPECT_TRUE(r.sliding);
  EXPECT_NEAR(r.sliding_force.y(), mu * F_N, 1e-12 * F_N);
}

TEST(Coulomb, DynamicLimitWithDashpotKeepsTheSpringConsistentS6) {
  FixedContact c{study_params()};
  c.params.sliding.mu_static = c.params.sliding.mu_dynamic = 0.2;
  c.params.sliding.gamma = 1e-3;
  const double F_N = (c.params.normal.k1 + c.params.normal.kc) * c.delta;
  const Vec3 vi(0.0, 0.3, 0.1);
  ref::Result r;
  for (int q = 0; q < 100; ++q) r = c.at(vi, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1e-6);
  ASSERT_TRUE(r.sliding);
  EXPECT_NEAR(r.sliding_force.norm(), 0.2 * F_N, 1e-12 * F_N);
  // Against the trial direction -k xi - gamma v, and xi = -(f + gamma v)/k.
  const Vec3 spring = -(r.sliding_force + c.params.sliding.gamma * r.sliding_velocity) / c.params.sliding.k;
  EXPECT_NEAR((c.history.sliding_spring - spring).norm(), 0.0, 1e-12 * spring.norm());
  EXPECT_LT(r.sliding_force.dot(r.sliding_velocity), 0.0);
}

TEST(Coulomb, SlipOfTwoFreeSpheresDecaysLinearlyAndStopsA9) {
  // Two equal free spheres at a fixed overlap (fixed F_N) with an initial slip u0 and no
  // rotation. The tangential force -mu_d F_N s decelerates the slip at
  // (1/m_i + 1/m_j + a'_i^2/I_i + a'_j^2/I_j) mu_d F_N = (2 + 5 (a'/a)^2) mu_d F_N / m, which is
  // model.md's 7 mu_d F_N / m for a' = a. mu_s = mu_d (otherwise the spring reloads between the
  // two limits), no tangential dashpot (it would let the contact stick early, once
  // gamma_t |dv| < k_t v dt), and a stiff spring, so that the elastic oscillation of the stuck
  // spring after t* is small: its slip amplitude is mu_d F_N / sqrt(k_t m/7).
  ContactParams p = study_params();
  p.sliding.mu_static = p.sliding.mu_dynamic = 0.3;
  p.sliding.gamma = 0.0;
  p.sliding.k = 2e4;
  p.normal.gamma = 0.0;
  const double a = 1e-3, delta = 1e-6, u0 = 0.01;
  TwoBodies s = two_bodies(a, a, 2000.0);
  const double m = s.mass[0], lever = a - delta / 2;
  const Vec3 n = Vec3::UnitX();
  s.x[0] = Vec3::Zero();
  s.x[1] = -n * (2 * a - delta);  // branch x0 - x1 along +n
  s.v[0] = Vec3(0, 0.5 * u0, 0);
  s.v[1] = Vec3(0, -0.5 * u0, 0);
  const double F_N = (p.normal.k1 + p.normal.kc) * delta;
  const double rate = (2.0 + 5.0 * (lever / a) * (lever / a)) * p.sliding.mu_dynamic * F_N / m;
  EXPECT_NEAR(rate, 7.0 * p.sliding.mu_dynamic * F_N / m, (10.0 / 7.0) * delta / a * rate) << "a' = a - delta/2";
  const double t_star = u0 / rate;
  const double dt = t_star / 2000.3;
  auto slip = [&] {
    const Vec3 v_c = s.v[0] - s.v[1] + lever * n.cross(s.w[0]) + lever * n.cross(s.w[1]);
    return (v_c - n * n.dot(v_c)).y();
  };
  // Positions are not advanced (fixed F_N); only the tangential force moves the bodies.
  auto step = [&] {
    half_kick(s, dt);
    evaluate(s, p, dt);
    s.force -= n * n.dot(s.force);
    half_kick(s, dt);
    s.time += dt;
  };
  // Already sliding at t = 0: the spring stands at the limit mu_d F_N / k_t along the slip (a fresh
  // spring would first load elastically for a few steps).
  s.history.sliding_spring = Vec3(0, p.sliding.mu_dynamic * F_N / p.sliding.k, 0);
  evaluate(s, p, dt);
  s.force -= n * n.dot(s.force);
  ASSERT_NEAR(s.result.coulomb_normal_force, F_N, 1e-12 * F_N);
  ASSERT_TRUE(s.result.sliding);
  double t_stop = -1.0;
  for (int q = 1; q < 2100; ++q) {
    step();
    if (s.time < t_star - dt) {
      // Constant force: velocity Verlet is exact up to round-off.
      ASSERT_NEAR(slip(), u0 - rate * s.time, 1e-10 * u0) << "step " << q;
      ASSERT_TRUE(s.result.sliding) << "step " << q;
      ASSERT_NEAR(s.result.sliding_force.norm(), p.sliding.mu_dynamic * F_N, 1e-12 * F_N);
    }
    if (t_stop < 0.0 && !s.result.sliding) t_stop = s.time;
  }
  ASSERT_GT(t_stop, 0.0) << "never stuck";
  EXPECT_NEAR(t_stop, t_star, 2.0 * dt);
  // After t*: stuck, the slip only oscillates elastically.
  const double amplitude = p.sliding.mu_dynamic * F_N / std::sqrt(p.sliding.k * m / 7.0);
  EXPECT_LT(amplitude, 0.05 * u0);
  for (int q = 0; q < 6000; ++q) {
    step();
    ASSERT_LE(std::abs(slip()), 1.05 * amplitude) << "t - t* = " << s.time - t_star;
  }
}

// A10/A11: rolling and torsion saturate at mu F_N L.
void expect_saturation(Lever lever, bool rolling) {
  FixedContact c{study_params()};
  c.params.lever = lever;
  TangentialParams& mode = rolling ? c.params.rolling : c.params.torsion;
  mode.mu_static = mode.mu_dynamic = 0.15;
  mode.gamma = 0.0;
  const double d_ij = c.a, L = lever == Lever::EffectiveDiameter ? d_ij : d_ij / 2.0;
  const double F_N = (c.params.normal.k1 + c.params.normal.kc) * c.delta;
  // Counter-rotation: w_j = -w_i keeps the contact point still (v_t = 0) for equal spheres.
  const Vec3 axis = rolling ? Vec3::UnitZ() : Vec3::UnitX();
  const double saturation = 0.15 * F_N * L;
  const double spin = 0.5 * saturation / (mode.k * L * L) / (2000.0 * 1e-7);  // saturates after ~2000 steps
  const Vec3 wi = spin * axis, wj = -spin * axis;
  const double dt = 1e-7;
  ref::Result r;
  int q = 0;
  for (; q < 4000; ++q) {
    r = c.at(Vec3::Zero(), wi, Vec3::Zero(), wj, dt);
    ASSERT_NEAR(r.sliding_velocity.norm(), 0.0, 1e-15);
    const Vec3& spring = rolling ? c.history.rolling_spring : c.history.torsion_spring;
    const bool limit = rolling ? r.rolling_limit : r.torsion_limit;
    if (limit) break;
    ASSERT_NEAR(r.torque_i.norm(), L * mode.k * spring.norm(), 1e-9 * saturation) << q;
  }
  ASSERT_LT(q, 4000) << "never saturated";
  for (int extra = 0; extra < 100; ++extra) r = c.at(Vec3::Zero(), wi, Vec3::Zero(), wj, dt);
  EXPECT_TRUE(rolling ? r.rolling_limit : r.torsion_limit);
  EXPECT_NEAR(r.torque_i.norm(), saturation, 1e-12 * saturation);
  EXPECT_NEAR(r.torque_j.norm(), saturation, 1e-12 * saturation);
  EXPECT_NEAR((r.torque_i + r.torque_j).norm(), 0.0, 1e-12 * saturation) << "Q2/Q3: no net torque";
  EXPECT_NEAR(r.force_i.cross(Vec3::UnitX()).norm(), 0.0, 1e-15) << "no tangential force";
  // The torque opposes the relative rotation.
  EXPECT_LT(r.torque_i.dot(wi - wj), 0.0);
}

TEST(RollingResistance, TorqueSaturatesAtMuFnLA10) {
  expect_saturation(Lever::EffectiveDiameter, true);
  expect_saturation(Lever::HalfEffectiveDiameter, true);
}

TEST(TorsionResistance, TorqueSaturatesAtMuFnLA11) {
  expect_saturation(Lever::EffectiveDiameter, false);
  expect_saturation(Lever::HalfEffectiveDiameter, false);
}

TEST(RollingResistance, UnequalSpheresUseTheEffectiveDiameter) {
  // K3 and Q2 with L = d_ij: spins chosen so that the contact point does not slide
  // (a'_i w_i + a'_j w_j = 0 in the tangent plane).
  ContactParams p = study_params();
  p.rolling.mu_static = p.rolling.mu_dynamic = 0.1;
  p.rolling.gamma = 0.0;
  const double ai = 1e-3, aj = 0.5e-3, delta = 1e-5, d_ij = 2 * ai * aj / (ai + aj);
  const double li = ai - delta / 2, lj = aj - delta / 2;
  const Vec3 wi(0, 0, 50.0), wj = -(li / lj) * wi;
  ref::History h;
  ref::Result r;
  for (int q = 0; q < 5000; ++q)
    r = ref::contact(ref::Body{Vec3::Zero(), wi, ai}, ref::Body{Vec3::Zero(), wj, aj}, Vec3(ai + aj - delta, 0, 0), h, p, 1e-6);
  EXPECT_NEAR(r.sliding_velocity.norm(), 0.0, 1e-15);
  const Vec3 expected_vr = -d_ij * Vec3::UnitX().cross(wi - wj);
  EXPECT_NEAR((r.rolling_velocity - expected_vr).norm(), 0.0, 1e-14 * expected_vr.norm());
  ASSERT_TRUE(r.rolling_limit);
  EXPECT_NEAR(r.torque_i.norm(), 0.1 * r.coulomb_normal_force * d_ij, 1e-12 * r.torque_i.norm());
}

// ---------------------------------------------------------------------------------------------
// A12: rigid rotation.

// The sliding and rolling springs are rotated into the new tangent plane and rescaled (S1), so a
// rigid rotation keeps their length to round-off. The torsion spring is only projected onto the
// new normal (S1 for o: xi <- n (n . xi), no rescale), so each step shortens it by the cosine of
// the angle theta_k the normal turned in that step: a loss of sum theta_k^2 / 2, first order in
// dt, which vanishes as dt -> 0. We check that exact S1 behaviour and that the loss is below
// that bound.
TEST(RigidRotation, GivesNoRelativeVelocityAndKeepsSpringLengthsA12) {
  const ContactParams p = study_params();
  const double ai = 1e-3, aj = 0.7e-3, delta = 2e-5;
  const Vec3 omega = Vec3(0.3, -0.5, 0.8).normalized() * 200.0;
  const Vec3 center(0.01, -0.02, 0.03);
  Vec3 ri = center + Vec3(0.4e-3, 0.1e-3, 0.0);
  Vec3 rj = ri - Vec3(1, 2, -1).normalized() * (ai + aj - delta);
  ref::History h;
  // Springs of the right kind for the current normal (S1), and below their Coulomb limits.
  const Vec3 n0 = (ri - rj).normalized();
  const Vec3 t0 = n0.cross(Vec3::UnitZ()).normalized();
  h.max_overlap = delta;
  h.sliding_spring = 1e-6 * t0;
  h.rolling_spring = 2e-7 * n0.cross(t0);
  h.torsion_spring = -3e-7 * n0;
  const double ls = h.sliding_spring.norm(), lr = h.rolling_spring.norm(), lo = h.torsion_spring.norm();
  const double dt = 1e-5;
  Vec3 n_previous = n0;
  double torsion_length = lo, theta_sq = 0.0;
  for (int q = 1; q <= 300; ++q) {  // 0.6 rad in total
    const Eigen::Matrix3d R = Eigen::AngleAxisd(omega.norm() * dt * q, omega.normalized()).toRotationMatrix();
    const Vec3 xi = center + R * (ri - center), xj = center + R * (rj - center);
    const ref::Body bi{omega.cross(xi - center), omega, ai}, bj{omega.cross(xj - center), omega, aj};
    const ref::Result r = ref::contact(bi, bj, xi - xj, h, p, dt);
    ASSERT_TRUE(r.touching);
    const double scale = omega.norm() * (ai + aj);
    ASSERT_NEAR(r.sliding_velocity.norm(), 0.0, 1e-13 * scale) << q;
    ASSERT_NEAR(r.rolling_velocity.norm(), 0.0, 1e-13 * scale) << q;
    ASSERT_NEAR(r.torsion_velocity.norm(), 0.0, 1e-13 * scale) << q;
    ASSERT_FALSE(r.sliding || r.rolling_limit || r.torsion_limit);
    ASSERT_NEAR(h.sliding_spring.norm(), ls, 1e-12 * ls) << q;
    ASSERT_NEAR(h.rolling_spring.norm(), lr, 1e-12 * lr) << q;
    // And the springs lie in the current frame: tangential, or along n for torsion.
    const Vec3 n = (xi - xj).normalized();
    torsion_length *= std::abs(n.dot(n_previous));
    const double theta = std::acos(std::min(1.0, n.dot(n_previous)));
    theta_sq += theta * theta;
    n_previous = n;
    ASSERT_NEAR(h.torsion_spring.norm(), torsion_length, 1e-12 * lo) << q;
    ASSERT_GE(h.torsion_spring.norm(), lo * (1.0 - 0.5 * theta_sq) * (1 - 1e-12)) << q;
    ASSERT_NEAR(h.sliding_spring.dot(n), 0.0, 1e-12 * ls);
    ASSERT_NEAR(h.rolling_spring.dot(n), 0.0, 1e-12 * lr);
    ASSERT_NEAR(h.torsion_spring.cross(n).norm(), 0.0, 1e-12 * lo);
  }
}

// ---------------------------------------------------------------------------------------------
// Random contacts that reach every branch, for the identities.

struct RandomContact {
  ref::Body bi, bj;
  Vec3 branch;
  ref::History history;
};

Vec3 random_vector(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> g(0.0, 1.0);
  return Vec3(g(rng), g(rng), g(rng)) * scale;
}

RandomContact random_contact(std::mt19937_64& rng, const ContactParams& p) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  RandomContact c;
  c.bi.radius = 1e-3 * (0.5 + u(rng));
  c.bj.radius = 1e-3 * (0.5 + u(rng));
  const double d_ij = 2 * c.bi.radius * c.bj.radius / (c.bi.radius + c.bj.radius);
  const double ds = delta_star(p, d_ij);
  const Vec3 n = random_vector(rng, 1.0).normalized();
  const double delta = 1.5 * ds * u(rng) + 1e-9;
  c.branch = n * (c.bi.radius + c.bj.radius - delta);
  c.bi.velocity = random_vector(rng, 0.05);
  c.bj.velocity = random_vector(rng, 0.05);
  c.bi.angular_velocity = random_vector(rng, 50.0);
  c.bj.angular_velocity = random_vector(rng, 50.0);
  c.history.max_overlap = std::min(ds, delta * (0.5 + 1.5 * u(rng)));  // loading, unloading, adhesive
  auto tangential = [&](double scale) {
    const Vec3 x = random_vector(rng, scale);
    return Vec3(x - n * n.dot(x));
  };
  // Springs up to a few times their Coulomb limits, so that both S5 and S6 are reached.
  const double F = p.normal.k2_hat * ds;
  c.history.sliding_spring = tangential(2.0 * F * p.sliding.mu_static / p.sliding.k * u(rng));
  c.history.rolling_spring = tangential(2.0 * F * p.rolling.mu_static / p.rolling.k * u(rng));
  c.history.torsion_spring = n * (2.0 * F * p.torsion.mu_static / p.torsion.k * (u(rng) - 0.5));
  return c;
}

ContactParams identity_params() {
  ContactParams p = study_params();
  p.normal.gamma = 2e-3;
  p.sliding.mu_static = 0.5;
  p.sliding.mu_dynamic = 0.4;
  p.rolling.mu_static = p.rolling.mu_dynamic = 0.1;
  p.torsion.mu_static = 0.12;
  p.torsion.mu_dynamic = 0.08;
  return p;
}

TEST(ContactIdentities, RandomContactsReachEveryBranch) {
  const ContactParams p = identity_params();
  std::mt19937_64 rng(7);
  int sliding = 0, rolling = 0, torsion = 0, sticking = 0, adhesive = 0, zero_fn = 0;
  for (int q = 0; q < 2000; ++q) {
    RandomContact c = random_contact(rng, p);
    const ref::Result r = ref::contact(c.bi, c.bj, c.branch, c.history, p, 1e-6);
    sliding += r.sliding;
    rolling += r.rolling_limit;
    torsion += r.torsion_limit;
    sticking += !r.sliding;
    adhesive += r.normal_force < 0.0;
    zero_fn += r.coulomb_normal_force == 0.0;
  }
  EXPECT_GT(sliding, 50);
  EXPECT_GT(rolling, 50);
  EXPECT_GT(torsion, 50);
  EXPECT_GT(sticking, 50);
  EXPECT_GT(adhesive, 50);
  EXPECT_GT(zero_fn, 5);
}

TEST(ContactIdentities, PowerOfForcesAndTorquesEqualsSumOverModesQ4) {
  // F_i . (v_i - v_j) + q_i . w_i + q_j . w_j = f_n v_n + f_t . v_t + f_r . v_r + f_o . v_o:
  // Q1 torques turn f_t . (v_i - v_j) into f_t . v_c, Q2/Q3 give f_r . v_r and f_o . v_o (Q4).
  for (const Lever lever : {Lever::EffectiveDiameter, Lever::HalfEffectiveDiameter}) {
    ContactParams p = identity_params();
    p.lever = lever;
    std::mt19937_64 rng(11);
    for (int q = 0; q < 1000; ++q) {
      RandomContact c = random_contact(rng, p);
      const ref::Result r = ref::contact(c.bi, c.bj, c.branch, c.history, p, 1e-6);
      const Vec3 n = c.branch.normalized();
      const double v_n = (c.bi.velocity - c.bj.velocity).dot(n);
      const double lhs = r.force_i.dot(c.bi.velocity - c.bj.velocity) + r.torque_i.dot(c.bi.angular_velocity) +
                         r.torque_j.dot(c.bj.angular_velocity);
      const double terms[4] = {r.normal_force * v_n, r.sliding_force.dot(r.sliding_velocity),
                               r.rolling_force.dot(r.rolling_velocity), r.torsion_force.dot(r.torsion_velocity)};
      double rhs = 0;
      double scale = std::abs(r.force_i.dot(c.bi.velocity - c.bj.velocity)) +
                     std::abs(r.torque_i.dot(c.bi.angular_velocity)) + std::abs(r.torque_j.dot(c.bj.angular_velocity));
      for (const double t : terms) {
        rhs += t;
        scale += std::abs(t);
      }
      ASSERT_NEAR(lhs, rhs, 1e-12 * scale) << "contact " << q;
    }
  }
}

TEST(ContactIdentities, RollingAndTorsionPowerEqualsForceTimesVelocityQ4) {
  // Each mode alone (the others switched off with mu = 0, which makes their force zero by S6):
  // q_i . w_i + q_j . w_j = f_X . v_X with the same L in K3/K4 and Q2/Q3.
  for (const Lever lever : {Lever::EffectiveDiameter, Lever::HalfEffectiveDiameter}) {
    for (const int mode : {1, 2}) {
      ContactParams p = identity_params();
      p.lever = lever;
      p.sliding.mu_static = p.sliding.mu_dynamic = 0.0;
      (mode == 1 ? p.torsion : p.rolling).mu_static = 0.0;
      (mode == 1 ? p.torsion : p.rolling).mu_dynamic = 0.0;
      std::mt19937_64 rng(13);
      for (int q = 0; q < 500; ++q) {
        RandomContact c = random_contact(rng, p);
        const ref::Result r = ref::contact(c.bi, c.bj, c.branch, c.history, p, 1e-6);
        ASSERT_EQ(r.sliding_force.norm(), 0.0);
        const double power = r.torque_i.dot(c.bi.angular_velocity) + r.torque_j.dot(c.bj.angular_velocity);
        const Vec3& f = mode == 1 ? r.rolling_force : r.torsion_force;
        const Vec3& v = mode == 1 ? r.rolling_velocity : r.torsion_velocity;
        ASSERT_NEAR(power, f.dot(v), 1e-12 * f.norm() * v.norm() + 1e-300) << "mode " << mode << " contact " << q;
        const double L = (lever == Lever::EffectiveDiameter ? 1.0 : 0.5) * 2 * c.bi.radius * c.bj.radius /
                         (c.bi.radius + c.bj.radius);
        ASSERT_NEAR(r.torque_i.norm(), L * f.norm(), 1e-12 * L * f.norm() + 1e-300);
      }
    }
  }
}

TEST(ContactIdentities, AngularMomentumAboutAnyPointIsConserved) {
  // Q1-Q3: r_ij x F_i + q_i + q_j = 0 (a'_i + a'_j = r, rolling and torsion torques cancel), so
  // the rate of change of the pair's angular momentum about any point vanishes.
  const ContactParams p = identity_params();
  std::mt19937_64 rng(17);
  for (int q = 0; q < 1000; ++q) {
    RandomContact c = random_contact(rng, p);
    const ref::Result r = ref::contact(c.bi, c.bj, c.branch, c.history, p, 1e-6);
    const Vec3 total = c.branch.cross(r.force_i) + r.torque_i + r.torque_j;
    const double scale = c.branch.norm() * r.force_i.norm() + r.torque_i.norm() + r.torque_j.norm();
    ASSERT_NEAR(total.norm(), 0.0, 1e-13 * scale) << q;
    // About an arbitrary point P: (r_i - P) x F_i + (r_j - P) x (-F_i) + q_i + q_j.
    const Vec3 P = random_vector(rng, 1e-2), rj = random_vector(rng, 1e-2), ri = rj + c.branch;
    const Vec3 about_p = (ri - P).cross(r.force_i) - (rj - P).cross(r.force_i) + r.torque_i + r.torque_j;
    ASSERT_NEAR(about_p.norm(), 0.0, 1e-11 * scale) << q;
  }
}

TEST(ContactIdentities, SwappingTheBodiesObeysNewtonsThirdLaw) {
  // The same contact stored as (j, i): branch and normal reversed; by model.md section 2 the
  // sliding and torsion springs change sign and the rolling spring does not. Then the force on j
  // is minus the force on i, the torques swap, and the updated history maps the same way.
  const ContactParams p = identity_params();
  std::mt19937_64 rng(19);
  for (int q = 0; q < 1000; ++q) {
    RandomContact c = random_contact(rng, p);
    ref::History hs = c.history;
    hs.sliding_spring = -hs.sliding_spring;
    hs.torsion_spring = -hs.torsion_spring;
    const ref::Result r = ref::contact(c.bi, c.bj, c.branch, c.history, p, 1e-6);
    const ref::Result s = ref::contact(c.bj, c.bi, -c.branch, hs, p, 1e-6);
    const double f = r.force_i.norm(), t = r.torque_i.norm() + r.torque_j.norm() + 1e-300;
    ASSERT_NEAR((s.force_i + r.force_i).norm(), 0.0, 1e-12 * f) << q;
    ASSERT_NEAR((s.torque_i - r.torque_j).norm(), 0.0, 1e-12 * t) << q;
    ASSERT_NEAR((s.torque_j - r.torque_i).norm(), 0.0, 1e-12 * t) << q;
    // d_ij = 2 a_i a_j / (a_i + a_j) rounds differently with i and j swapped: 1e-12, not bitwise.
    ASSERT_NEAR(s.normal_force, r.normal_force, 1e-12 * f) << q;
    ASSERT_EQ(s.flags, r.flags) << q;
    ASSERT_NEAR(hs.max_overlap, c.history.max_overlap, 1e-12 * c.history.max_overlap) << q;
    const double xs = c.history.sliding_spring.norm() + 1e-300, xr = c.history.rolling_spring.norm() + 1e-300,
                 xo = c.history.torsion_spring.norm() + 1e-300;
    ASSERT_NEAR((hs.sliding_spring + c.history.sliding_spring).norm(), 0.0, 1e-12 * xs) << q;
    ASSERT_NEAR((hs.rolling_spring - c.history.rolling_spring).norm(), 0.0, 1e-12 * xr) << q;
    ASSERT_NEAR((hs.torsion_spring + c.history.torsion_spring).norm(), 0.0, 1e-12 * xo) << q;
  }
}

TEST(ContactIdentities, ForceOnJIsMinusForceOnIThroughTheLoop) {
  // contact_loop writes one force per pair, "on j it is minus this" (arrays.hpp); the engine's
  // pass applies it to both. Check the force on i written by the loop for (i, j) is minus that
  // written for the swapped pair (j, i) with the swapped springs.
  const ContactParams p = identity_params();
  std::mt19937_64 rng(23);
  RandomContact c = random_contact(rng, p);
  const Vec3 rj(0.3e-2, 0.4e-2, 0.5e-2), ri = rj + c.branch;
  double x[2] = {ri.x(), rj.x()}, y[2] = {ri.y(), rj.y()}, z[2] = {ri.z(), rj.z()};
  double vx[2] = {c.bi.velocity.x(), c.bj.velocity.x()}, vy[2] = {c.bi.velocity.y(), c.bj.velocity.y()},
         vz[2] = {c.bi.velocity.z(), c.bj.velocity.z()};
  double wx[2] = {c.bi.angular_velocity.x(), c.bj.angular_velocity.x()},
         wy[2] = {c.bi.angular_velocity.y(), c.bj.angular_velocity.y()},
         wz[2] = {c.bi.angular_velocity.z(), c.bj.angular_velocity.z()};
  double radius[2] = {c.bi.radius, c.bj.radius};
  const swell::kernels::ParticleView pv{x, y, z, vx, vy, vz, wx, wy, wz, radius};
  std::int32_t pi[2] = {0, 1}, pj[2] = {1, 0};
  const swell::kernels::PairView pairs{pi, pj};
  const auto& h = c.history;
  double mo[2] = {h.max_overlap, h.max_overlap};
  double sx[2] = {h.sliding_spring.x(), -h.sliding_spring.x()}, sy[2] = {h.sliding_spring.y(), -h.sliding_spring.y()},
         sz[2] = {h.sliding_spring.z(), -h.sliding_spring.z()};
  double rx[2] = {h.rolling_spring.x(), h.rolling_spring.x()}, ry[2] = {h.rolling_spring.y(), h.rolling_spring.y()},
         rz[2] = {h.rolling_spring.z(), h.rolling_spring.z()};
  double ox[2] = {h.torsion_spring.x(), -h.torsion_spring.x()}, oy[2] = {h.torsion_spring.y(), -h.torsion_spring.y()},
         oz[2] = {h.torsion_spring.z(), -h.torsion_spring.z()};
  // Pairs 0 and 1 are in slots 0 and 1 of every blocked field (kernels::blocked_slot: k < 8).
  const swell::kernels::HistoryView hv{mo, sx, sy, sz, rx, ry, rz, ox, oy, oz};
  double fx[2], fy[2], fz[2], tix[2], tiy[2], tiz[2], tjx[2], tjy[2], tjz[2], fn[2], ov[2];
  std::uint8_t flags[2];
  const swell::kernels::PairResultView out{fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, fn, ov, flags};
  ref::contact_loop(pv, pairs, hv, out, 0, 2, 1.0, p, 1e-6);
  const double f = std::sqrt(fx[0] * fx[0] + fy[0] * fy[0] + fz[0] * fz[0]);
  ASSERT_GT(f, 0.0);
  EXPECT_NEAR(fx[0] + fx[1], 0.0, 1e-12 * f);
  EXPECT_NEAR(fy[0] + fy[1], 0.0, 1e-12 * f);
  EXPECT_NEAR(fz[0] + fz[1], 0.0, 1e-12 * f);
  EXPECT_EQ(flags[0], flags[1]);
}

// ---------------------------------------------------------------------------------------------
// Frame invariance.

TEST(ContactIdentities, RotatingThePairAndItsSpringsRotatesTheOutputs) {
  const ContactParams p = identity_params();
  std::mt19937_64 rng(29);
  for (int q = 0; q < 500; ++q) {
    RandomContact c = random_contact(rng, p);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(6.0 * std::uniform_real_distribution<double>(0, 1)(rng), random_vector(rng, 1).normalized())
            .toRotationMatrix();
    RandomContact d = c;
    d.branch = R * c.branch;
    d.bi.velocity = R * c.bi.velocity;
    d.bj.velocity = R * c.bj.velocity;
    d.bi.angular_velocity = R * c.bi.angular_velocity;  // proper rotation: pseudovectors rotate too
    d.bj.angular_velocity = R * c.bj.angular_velocity;
    d.history.sliding_spring = R * c.history.sliding_spring;
    d.history.rolling_spring = R * c.history.rolling_spring;
    d.history.torsion_spring = R * c.history.torsion_spring;
    const ref::Result r = ref::contact(c.bi, c.bj, c.branch, c.history, p, 1e-6);
    const ref::Result s = ref::contact(d.bi, d.bj, d.branch, d.history, p, 1e-6);
    // Rotating the inputs rounds them at a few eps; the overlap a_i + a_j - |R r_ij| then carries
    // ~eps r of error, eps r / delta relative: up to 2e-16 * 2e-3 / 1e-9 = 4e-10 for the smallest
    // overlaps drawn (1e-9). The outputs inherit that: tolerance 1e-9 relative.
    ASSERT_EQ(s.flags, r.flags) << q;
    ASSERT_NEAR(s.overlap, r.overlap, 1e-13 * c.branch.norm());
    ASSERT_NEAR(s.normal_force, r.normal_force, 1e-9 * std::abs(r.normal_force) + 1e-12 * r.force_i.norm());
    auto near = [&](const Vec3& a, const Vec3& b, const char* what) {
      ASSERT_NEAR((a - R * b).norm(), 0.0, 1e-9 * b.norm() + 1e-300) << what << " contact " << q;
    };
    near(s.force_i, r.force_i, "force");
    near(s.torque_i, r.torque_i, "torque_i");
    near(s.torque_j, r.torque_j, "torque_j");
    near(d.history.sliding_spring, c.history.sliding_spring, "sliding spring");
    near(d.history.rolling_spring, c.history.rolling_spring, "rolling spring");
    near(d.history.torsion_spring, c.history.torsion_spring, "torsion spring");
    ASSERT_NEAR(d.history.max_overlap, c.history.max_overlap, 1e-9 * c.history.max_overlap);
  }
}

TEST(ContactIdentities, TranslatingThePairChangesNothing) {
  // Through contact_loop, which takes positions: shift both bodies by the same vector (in a box
  // large enough that no image is involved). Only the round-off of the shifted positions differs.
  const ContactParams p = identity_params();
  std::mt19937_64 rng(31);
  for (int q = 0; q < 200; ++q) {
    RandomContact c = random_contact(rng, p);
    const Vec3 rj = random_vector(rng, 1e-2), shift = random_vector(rng, 0.3);
    ref::Result results[2];
    ref::History histories[2];
    for (int pass = 0; pass < 2; ++pass) {
      const Vec3 b = rj + (pass ? shift : Vec3::Zero()), a = b + c.branch;
      const auto r = swell::testing::contact_loop_one_pair(a, b, c.bi, c.bj, c.history, 100.0, p, 1e-6);
      results[pass].force_i = r.force_i;
      results[pass].torque_i = r.torque_i;
      results[pass].torque_j = r.torque_j;
      results[pass].normal_force = r.normal_force;
      results[pass].flags = r.flags;
      histories[pass] = r.history;
    }
    const double f = results[0].force_i.norm(), t = results[0].torque_i.norm();
    // The shifted positions are rounded: the branch vector changes by a few ulp of the
    // coordinates, e = 8 eps (|r_j| + |shift|) absolute. The overlap changes by e, the normal by
    // e/r; forces change by k2_hat e (elastic), gamma |v| e / r (dashpot direction) and the
    // springs' rotation, torques by the lever times that. Bound: (k2_hat + kc) e + 1e-12 |F|.
    const double e = 8.0 * kEps * (rj.norm() + shift.norm() + c.branch.norm());
    const double force_tol = (p.normal.k2_hat + p.normal.kc) * e + 1e-12 * f;
    ASSERT_EQ(results[1].flags, results[0].flags);
    ASSERT_NEAR((results[1].force_i - results[0].force_i).norm(), 0.0, force_tol) << q;
    ASSERT_NEAR((results[1].torque_i - results[0].torque_i).norm(), 0.0, 2e-3 * force_tol + 1e-12 * t) << q;
    ASSERT_NEAR(histories[1].max_overlap, histories[0].max_overlap, e) << q;
  }
}

// ---------------------------------------------------------------------------------------------
// delta -> 0+, zero springs, zero velocities.

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

void expect_finite(const ref::Result& r, const ref::History& h, const std::string& what) {
  EXPECT_TRUE(std::isfinite(r.normal_force) && std::isfinite(r.coulomb_normal_force) && std::isfinite(r.overlap))
      << what;
  for (const Vec3* v : {&r.force_i, &r.torque_i, &r.torque_j, &r.sliding_force, &r.rolling_force, &r.torsion_force,
                        &r.sliding_velocity, &r.rolling_velocity, &r.torsion_velocity})
    EXPECT_TRUE(finite(*v)) << what;
  EXPECT_TRUE(std::isfinite(h.max_overlap) && finite(h.sliding_spring) && finite(h.rolling_spring) &&
              finite(h.torsion_spring))
      << what;
}

TEST(SmallOverlap, NoNaNOrInfAsDeltaGoesToZero) {
  // delta = a_i + a_j - r cannot be smaller than ulp(a_i + a_j) ~ 2e-16 (a_i + a_j): at the
  // study's radii the smallest overlaps are ~4e-19. Smaller ones need smaller radii; radii
  // below ~1e-154 are out of reach because |r_ij| = sqrt(r_ij . r_ij) underflows to 0 (see the
  // note in the report), so the scales here go down to 1e-150, i.e. overlaps down to ~3e-166.
  // Each scale runs from 1 ulp to 1e-10 of the diameter (1e-12 at a = 1e-3).
  const ContactParams p = identity_params();
  for (const Lever lever : {Lever::EffectiveDiameter, Lever::HalfEffectiveDiameter}) {
    ContactParams q = p;
    q.lever = lever;
    for (const double a : {1e-3, 1e-50, 1e-150}) {
      for (const int ulps : {1, 2, 1000, 1000000}) {
        double r = 2.0 * a;
        for (int k = 0; k < ulps && k < 1000; ++k) r = std::nextafter(r, 0.0);
        if (ulps > 1000) r = 2.0 * a * (1.0 - 1e-10);
        for (const bool moving : {false, true}) {
          for (const bool springs : {false, true}) {
            ref::History h;
            if (springs) {
              h.max_overlap = 1e-310;  // a subnormal history, below the overlap: N2 replaces it
              h.sliding_spring = Vec3(0, 1e-300, 0);
              h.rolling_spring = Vec3(0, 0, 1e-160);
              h.torsion_spring = Vec3(1e-200, 0, 0);
            }
            const Vec3 v = moving ? Vec3(0.1, 0.2, -0.3) : Vec3::Zero();
            const Vec3 w = moving ? Vec3(5, -7, 11) : Vec3::Zero();
            const ref::Result res = ref::contact(ref::Body{v, w, a}, ref::Body{-v, w, a}, Vec3(r, 0, 0), h, q, 1e-6);
            const std::string what = "a " + std::to_string(std::log10(a)) + " ulps " + std::to_string(ulps) +
                                     (moving ? " moving" : " still") + (springs ? " springs" : " no springs");
            EXPECT_TRUE(res.touching) << what;
            EXPECT_GT(res.overlap, 0.0) << what;
            if (ulps <= 1000) {
              EXPECT_LE(res.overlap, 2.0 * a * 1001.0 * kEps) << what;
            }
            expect_finite(res, h, what);
          }
        }
      }
    }
  }
  // Exactly touching and apart: not a contact, the history is cleared (N8).
  ref::History h;
  h.max_overlap = 1e-5;
  h.sliding_spring = Vec3(0, 1e-6, 0);
  const ref::Result touching = ref::contact(ref::Body{Vec3::Zero(), Vec3::Zero(), 1e-3},
                                            ref::Body{Vec3::Zero(), Vec3::Zero(), 1e-3}, Vec3(2e-3, 0, 0), h, p, 1e-6);
  EXPECT_FALSE(touching.touching);
  EXPECT_EQ(touching.flags, swell::kernels::kApartZeroed);
  EXPECT_EQ(touching.force_i, Vec3::Zero());
  EXPECT_EQ(h.max_overlap, 0.0);
  EXPECT_EQ(h.sliding_spring, Vec3::Zero());
}

TEST(SmallOverlap, ZeroSpringsAndZeroVelocitiesGiveTheNormalForceOnly) {
  const ContactParams p = identity_params();
  ref::History h;
  const double a = 1e-3, delta = 1e-6;
  const ref::Result r = ref::contact(ref::Body{Vec3::Zero(), Vec3::Zero(), a}, ref::Body{Vec3::Zero(), Vec3::Zero(), a},
                                     Vec3(0, 2 * a - delta, 0), h, p, 1e-6);
  EXPECT_EQ(h.sliding_spring, Vec3::Zero());
  EXPECT_EQ(h.rolling_spring, Vec3::Zero());
  EXPECT_EQ(h.torsion_spring, Vec3::Zero());
  EXPECT_EQ(r.torque_i, Vec3::Zero());
  EXPECT_EQ(r.torque_j, Vec3::Zero());
  EXPECT_FALSE(r.sliding || r.rolling_limit || r.torsion_limit);
  EXPECT_NEAR(r.force_i.y(), p.normal.k1 * delta, 1e-9 * p.normal.k1 * delta);
  EXPECT_EQ(r.force_i.x(), 0.0);
  EXPECT_EQ(r.force_i.z(), 0.0);
}

// ---------------------------------------------------------------------------------------------
// S6 with F_N = 0.

TEST(CoulombScale, ZeroNormalForceGivesZeroTangentialForcesS6) {
  // A contact separating so fast that the dashpot outweighs the adhesion: f_n + kc delta < 0,
  // so F_N = max(0, f_n + kc delta) = 0 (S3) and every mode has f_X = 0, xi = -gamma_X v_X / k_X.
  ContactParams p = identity_params();
  const double a = 1e-3, delta = 1e-5;
  ref::History h;
  h.max_overlap = delta;
  h.sliding_spring = Vec3(0, 1e-6, 0);
  h.rolling_spring = Vec3(0, 0, 1e-6);
  h.torsion_spring = Vec3(1e-6, 0, 0);
  const double vn = 2.0 * (p.normal.kc + p.normal.k1) * delta / p.normal.gamma;
  const ref::Body bi{Vec3(0.5 * vn, 0.01, 0.0), Vec3(3.0, 0.0, 5.0), a};
  const ref::Body bj{Vec3(-0.5 * vn, 0.0, 0.0), Vec3(-1.0, 2.0, 0.0), a};
  const ref::Result r = ref::contact(bi, bj, Vec3(2 * a - delta, 0, 0), h, p, 1e-6);
  ASSERT_TRUE(r.touching);
  EXPECT_LT(r.normal_force + p.normal.kc * delta, 0.0);
  EXPECT_EQ(r.coulomb_normal_force, 0.0);
  EXPECT_EQ(r.sliding_force, Vec3::Zero());
  EXPECT_EQ(r.rolling_force, Vec3::Zero());
  EXPECT_EQ(r.torsion_force, Vec3::Zero());
  EXPECT_TRUE(r.sliding && r.rolling_limit && r.torsion_limit);
  const double tol = 1e-15;
  EXPECT_NEAR((h.sliding_spring + p.sliding.gamma * r.sliding_velocity / p.sliding.k).norm(), 0.0, tol);
  EXPECT_NEAR((h.rolling_spring + p.rolling.gamma * r.rolling_velocity / p.rolling.k).norm(), 0.0, tol);
  EXPECT_NEAR((h.torsion_spring + p.torsion.gamma * r.torsion_velocity / p.torsion.k).norm(), 0.0, tol);
  EXPECT_NEAR((r.force_i - r.normal_force * Vec3::UnitX()).norm(), 0.0, 1e-15 * std::abs(r.normal_force));
  EXPECT_EQ(r.torque_i, Vec3::Zero());
  EXPECT_EQ(r.torque_j, Vec3::Zero());
}

TEST(CoulombScale, ZeroNormalForceWithoutSpringOrMotionIsStatic) {
  // f0 = 0 and F_N = 0: S5 holds (0 <= 0), nothing is at a limit and nothing divides by |f0|.
  ContactParams p = identity_params();
  p.normal.kc = 0.0;
  p.coulomb = CoulombNormalForce::Absolute;
  const double a = 1e-3;
  ref::History h;
  h.max_overlap = 0.5 * delta_star(p, a);  // delta below delta0: f_el < 0 = -kc delta, N6 gives 0
  const ref::Result r = ref::contact(ref::Body{Vec3::Zero(), Vec3::Zero(), a}, ref::Body{Vec3::Zero(), Vec3::Zero(), a},
                                     Vec3(2 * a - 1e-7, 0, 0), h, p, 1e-6);
  EXPECT_EQ(r.normal_force, 0.0);
  EXPECT_EQ(r.coulomb_normal_force, 0.0);
  EXPECT_FALSE(r.sliding || r.rolling_limit || r.torsion_limit);
  expect_finite(r, h, "static at F_N = 0");
}

// ---------------------------------------------------------------------------------------------
// Options.

TEST(ContactOptions, HalfEffectiveDiameterHalvesRollingAndTorsionLever) {
  std::mt19937_64 rng(37);
  ContactParams full = identity_params(), half = identity_params();
  half.lever = Lever::HalfEffectiveDiameter;
  int both_saturated = 0;
  for (int q = 0; q < 200; ++q) {
    RandomContact c = random_contact(rng, full);
    ref::History hf = c.history, hh = c.history;
    const ref::Result rf = ref::contact(c.bi, c.bj, c.branch, hf, full, 1e-6);
    const ref::Result rh = ref::contact(c.bi, c.bj, c.branch, hh, half, 1e-6);
    ASSERT_EQ(rh.rolling_velocity, 0.5 * rf.rolling_velocity);  // exact: d_ij/2
    ASSERT_EQ(rh.torsion_velocity, 0.5 * rf.torsion_velocity);
    ASSERT_EQ(rh.sliding_velocity, rf.sliding_velocity);        // the contact-point lever a' is not L
    ASSERT_EQ(rh.sliding_force, rf.sliding_force);
    ASSERT_EQ(rh.force_i, rf.force_i);
    if (rf.rolling_limit && rh.rolling_limit && rf.torsion_limit && rh.torsion_limit) {
      // Both saturated: quasi-forces of the same size mu F_N (their directions differ, since
      // v_r and v_o halve), so the rolling (perpendicular to n) and torsion (along n) parts of
      // the torque on i halve in size. The sliding part -a'_i n x f_t is taken out first.
      ++both_saturated;
      const Vec3 n = c.branch.normalized();
      const Vec3 tf = rf.torque_i + n.cross(rf.sliding_force) * (c.bi.radius - rf.overlap / 2);
      const Vec3 th = rh.torque_i + n.cross(rh.sliding_force) * (c.bi.radius - rh.overlap / 2);
      const double scale = tf.norm();
      ASSERT_NEAR(std::abs(th.dot(n)), 0.5 * std::abs(tf.dot(n)), 1e-12 * scale) << q;
      ASSERT_NEAR((th - n * n.dot(th)).norm(), 0.5 * (tf - n * n.dot(tf)).norm(), 1e-12 * scale) << q;
    }
  }
  EXPECT_GT(both_saturated, 5);
}

TEST(ContactOptions, AbsoluteCoulombNormalForceIsMagnitudeOfFn) {
  // An adhesive contact (f_n < 0): AdhesionCorrected F_N = max(0, f_n + kc delta), Absolute
  // F_N = |f_n| (S3); the sliding limit follows F_N.
  ContactParams corrected = identity_params(), absolute = identity_params();
  absolute.coulomb = CoulombNormalForce::Absolute;
  corrected.normal.gamma = absolute.normal.gamma = 0.0;
  const double a = 1e-3, ds = delta_star(corrected, a), dm = 0.8 * ds;
  const double k2 = k2_of(corrected, a, dm), delta0 = (1 - corrected.normal.k1 / k2) * dm;
  const double delta = 0.8 * delta0;  // between delta_min and delta0: adhesive, on the k2 line
  const Vec3 vi(0, 100.0, 0);         // fast tangential motion: sliding at once
  for (const ContactParams* p : {&corrected, &absolute}) {
    ref::History h;
    h.max_overlap = dm;
    const ref::Result r = ref::contact(ref::Body{vi, Vec3::Zero(), a}, ref::Body{Vec3::Zero(), Vec3::Zero(), a},
                                       Vec3(2 * a - delta, 0, 0), h, *p, 1e-6);
    const double f_n = k2 * (delta - delta0);
    ASSERT_LT(f_n, 0.0);
    ASSERT_GT(f_n, -corrected.normal.kc * delta);
    EXPECT_NEAR(r.normal_force, f_n, 1e-9 * std::abs(f_n));
    const double F_N = p->coulomb == CoulombNormalForce::Absolute ? std::abs(f_n) : f_n + p->normal.kc * delta;
    EXPECT_NEAR(r.coulomb_normal_force, F_N, 1e-9 * F_N);
    ASSERT_TRUE(r.sliding);
    EXPECT_NEAR(r.sliding_force.norm(), p->sliding.mu_dynamic * F_N, 1e-9 * F_N);
    EXPECT_TRUE(r.flags & swell::kernels::kAdhesive);
  }
}

}  // namespace

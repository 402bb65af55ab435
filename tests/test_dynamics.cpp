// Whole-Simulation dynamics on small systems: momentum conservation without background damping,
// free-particle damping A13, the growth law A14 with D3 and the exact landing on nu_max, and
// determinism (same config, same bits; another seed, other bits).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/engine/stability.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kEps = std::numeric_limits<double>::epsilon();

// N = 64 at the default lattice spacing (0.025/12) and radius, so nu0 = 0.0579 as in the study;
// growth a thousand times faster than the study's, so that a run takes a few thousand steps.
std::vector<std::string> small_system() {
  return {"system.n_per_side=4", "system.box_length=0.008333333333333333", "growth.rate=20"};
}

swell::Config config_with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return swell::parse_config("", base);
}

// ---------------------------------------------------------------------------------------------
// Momentum.

TEST(Momentum, IsConservedWithoutBackgroundDamping) {
  // Contact forces are applied as +F to i and -F to j; growth scales every mass by the same
  // factor. So the total momentum, zero after G2, stays zero up to the rounding of the kicks:
  // each step rounds each particle's momentum change at ~eps of the momentum in play, a random
  // walk of ~sqrt(steps) N eps ~ 70 * 64 * 1.1e-16 = 5e-13 of sum m|v| over 5000 steps; we
  // allow 1e-12 of sum m|v|.
  swell::Simulation sim(config_with(small_system(), {"damping.background=0", "damping.background_rotational=0",
                                                     "growth.target_volume_fraction=0.7", "disorder.speed=0.3"}));
  std::int64_t max_contacts = 0;
  auto check = [&] {
    const auto& p = sim.particles();
    double px = 0, py = 0, pz = 0, scale = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      px += p.mass[k] * p.vx[k];
      py += p.mass[k] * p.vy[k];
      pz += p.mass[k] * p.vz[k];
      scale += p.mass[k] * std::sqrt(p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k]);
    }
    ASSERT_GT(scale, 0.0);
    ASSERT_LE(std::sqrt(px * px + py * py + pz * pz), 1e-12 * scale) << "step " << sim.step_count();
  };
  check();
  while (!sim.finished()) {
    sim.step();
    check();
    if (HasFatalFailure()) return;
    max_contacts = std::max(max_contacts, sim.sample().contacts);
  }
  EXPECT_GT(sim.step_count(), 3000);
  EXPECT_GT(max_contacts, 64) << "dense at the end";
}

TEST(Momentum, BackgroundDampingIsOffWhenSetToZero) {
  // With damping 0 and no contacts (no disorder: the lattice stays put), a uniform drift keeps
  // its speed exactly.
  swell::Simulation sim(config_with(small_system(), {"damping.background=0", "damping.background_rotational=0",
                                                     "disorder.speed=0", "relaxation.duration=0.01"}));
  sim.set_phase(swell::Phase::Relaxation);
  auto& p = sim.mutable_particles();
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.vx[k] = 0.01;
    p.wz[k] = 20.0;
  }
  sim.refresh();
  for (int q = 0; q < 500; ++q) sim.step();
  for (std::size_t k = 0; k < p.size(); ++k) {
    EXPECT_EQ(sim.particles().vx[k], 0.01);
    EXPECT_EQ(sim.particles().wz[k], 20.0);
  }
}

// ---------------------------------------------------------------------------------------------
// A13: free particles.

TEST(FreeParticle, DampingDecaysVelocityAndSpinExponentiallyA13) {
  // Every particle gets the same v0 and w0: the lattice translates rigidly and no pair ever
  // touches, so each particle is free. Radius fixed (relaxation phase).
  const double T = 0.06;
  swell::Simulation sim(config_with(small_system(), {"disorder.speed=0", "relaxation.duration=" + std::to_string(T)}));
  sim.set_phase(swell::Phase::Relaxation);
  const double v0[3] = {0.05, -0.02, 0.01}, w0[3] = {100.0, -50.0, 30.0};
  auto& mp = sim.mutable_particles();
  for (std::size_t k = 0; k < mp.size(); ++k) {
    mp.vx[k] = v0[0];
    mp.vy[k] = v0[1];
    mp.vz[k] = v0[2];
    mp.wx[k] = w0[0];
    mp.wy[k] = w0[1];
    mp.wz[k] = w0[2];
  }
  sim.refresh();  // forces -gamma_b v0, torques -gamma_br a^2 w0
  const auto& p = sim.particles();
  const double m = p.mass[0], a = p.radius[0];
  const double gb = sim.config().damping.background, gbr = sim.config().damping.background_rotational;
  const double rate_v = gb / m, rate_w = 2.5 * gbr / m;  // gamma_br a^2 / I = (5/2) gamma_br / m
  EXPECT_DOUBLE_EQ(gbr * a * a / (0.4 * m * a * a), rate_w);
  // Velocity Verlet with the force taken at the half-step velocity (I1): with c = rate dt / 2,
  // u_{n+1/2} = v_n - c u_{n-1/2} and v_{n+1} = u_{n+1/2} (1 - c). The same recurrence here, in
  // double, reproduces the engine to round-off.
  double u_v = 1.0, v_v = 1.0, u_w = 1.0, v_w = 1.0;  // in units of v0, w0; the first force uses v0
  double max_dt = 0.0;
  while (!sim.finished()) {
    sim.step();
    const double dt = sim.dt();
    max_dt = std::max(max_dt, dt);
    u_v = v_v - rate_v * 0.5 * dt * u_v;
    v_v = u_v * (1.0 - rate_v * 0.5 * dt);
    u_w = v_w - rate_w * 0.5 * dt * u_w;
    v_w = u_w * (1.0 - rate_w * 0.5 * dt);
    const double t = sim.time();
    // Against the continuum A13: the scheme's decay per step is 1 - rate dt instead of
    // exp(-rate dt), a relative error of (rate dt)^2 / 2 per step, (rate t)(rate dt)/2 after
    // time t (5e-5 for the velocity at t = T). Allow 1.5 times that bound.
    const double tol_v = 1.5 * 0.5 * rate_v * t * rate_v * max_dt + 1e-12;
    const double tol_w = 1.5 * 0.5 * rate_w * t * rate_w * max_dt + 1e-12;
    for (std::size_t k = 0; k < p.size(); k += 7) {
      const double vs[3] = {p.vx[k], p.vy[k], p.vz[k]}, ws[3] = {p.wx[k], p.wy[k], p.wz[k]};
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(vs[c], v0[c] * v_v, 1e-12 * std::abs(v0[c])) << "recurrence, step " << sim.step_count();
        ASSERT_NEAR(ws[c], w0[c] * v_w, 1e-12 * std::abs(w0[c])) << "recurrence, step " << sim.step_count();
        ASSERT_NEAR(vs[c], v0[c] * std::exp(-rate_v * t), tol_v * std::abs(v0[c])) << "A13, t = " << t;
        ASSERT_NEAR(ws[c], w0[c] * std::exp(-rate_w * t), tol_w * std::abs(w0[c])) << "A13, t = " << t;
      }
    }
  }
  EXPECT_NEAR(sim.time(), T, 1e-12 * T);
  EXPECT_GT(rate_v * T, 1.0) << "more than one e-folding";
  EXPECT_EQ(sim.sample().contacts, 0);
  EXPECT_EQ(p.radius[0], a) << "no growth in the relaxation phase";
}

// ---------------------------------------------------------------------------------------------
// A14 and D3.

TEST(Growth, RadiusAndVolumeFractionFollowTheExactLawA14) {
  const swell::Config config = config_with(small_system(), {"growth.target_volume_fraction=0.3"});
  swell::Simulation sim(config);
  const double a0 = config.system.radius, g = config.growth.rate, nu0 = config.initial_volume_fraction();
  const double nu_max = config.growth.target_volume_fraction;
  EXPECT_DOUBLE_EQ(sim.volume_fraction(), nu0);
  EXPECT_NEAR(sim.sample().volume_fraction, nu0, 1e-14 * nu0);
  std::int64_t steps = 0;
  while (sim.phase() == swell::Phase::Growth) {
    const double a_before = sim.particles().radius[0];
    sim.step();
    ++steps;
    // D3: dt = t_c(k2_hat, m_ij of the radius at the start of the step)/n_c, except the shortened
    // last step.
    if (sim.phase() == swell::Phase::Growth) {
      const double expected_dt = swell::contact_duration(config, a_before) / config.time.steps_per_contact;
      ASSERT_NEAR(sim.dt(), expected_dt, 1e-12 * expected_dt) << "step " << steps;
      // A14 to round-off: each step multiplies by a rounded exp(g dt) and adds a rounded dt, so
      // the relative error grows by a few eps per step; allow 4 eps per step (radius) and
      // 12 eps per step (nu, a cube).
      const double t = sim.time();
      const double tol = 4.0 * kEps * static_cast<double>(steps) * (1.0 + g * t);
      for (std::size_t k = 0; k < sim.particles().size(); k += 9)
        ASSERT_NEAR(sim.particles().radius[k], a0 * std::exp(g * t), tol * a0 * std::exp(g * t)) << "step " << steps;
      ASSERT_NEAR(sim.volume_fraction(), nu0 * std::exp(3 * g * t), 3 * tol * nu0 * std::exp(3 * g * t));
      ASSERT_NEAR(sim.sample().volume_fraction, nu0 * std::exp(3 * g * t), 3 * tol * nu0 * std::exp(3 * g * t));
      // Mass and inertia follow the radius (G3).
      const double r = sim.particles().radius[0];
      const double mass = config.system.density * 4.0 / 3.0 * kPi * r * r * r;
      ASSERT_NEAR(1.0 / sim.particles().inv_mass[0], mass, 1e-14 * mass);
      ASSERT_NEAR(1.0 / sim.particles().inv_inertia[0], 0.4 * mass * r * r, 1e-14 * mass * r * r);
    }
  }
  EXPECT_GT(steps, 500);
  // The last step lands on nu_max exactly (G3); the radii then give nu_max to round-off.
  EXPECT_EQ(sim.volume_fraction(), nu_max);
  EXPECT_NEAR(sim.sample().volume_fraction, nu_max, 1e-12);
  EXPECT_NEAR(sim.actual_volume_fraction(), nu_max, 1e-12);
  EXPECT_NEAR(sim.particles().radius[0], a0 * std::cbrt(nu_max / nu0), 1e-12 * a0);
  const double t_growth = std::log(nu_max / nu0) / (3.0 * g);
  EXPECT_NEAR(sim.time(), t_growth, 4.0 * kEps * static_cast<double>(steps) * t_growth);
  EXPECT_EQ(sim.phase(), swell::Phase::Done);
  // Done: further steps change nothing.
  const double t_end = sim.time();
  sim.step();
  EXPECT_EQ(sim.time(), t_end);
  EXPECT_EQ(sim.volume_fraction(), nu_max);
}

TEST(Growth, EveryParticleKeepsItsVelocityThroughGrowth) {
  // G3: growth changes radius, mass and inertia but not the velocities; with damping and contacts
  // off, the velocities of a rigidly drifting lattice only decay by the damping, which is zero here.
  swell::Simulation sim(config_with(small_system(), {"growth.target_volume_fraction=0.1", "disorder.speed=0",
                                                     "damping.background=0", "damping.background_rotational=0"}));
  auto& p = sim.mutable_particles();
  for (std::size_t k = 0; k < p.size(); ++k) p.vy[k] = -0.02;
  sim.refresh();
  while (!sim.finished()) sim.step();
  for (std::size_t k = 0; k < p.size(); ++k) EXPECT_EQ(sim.particles().vy[k], -0.02);
  EXPECT_GT(sim.particles().radius[0], sim.config().system.radius);
}

// ---------------------------------------------------------------------------------------------
// Determinism.

void expect_same_sample(const swell::Sample& a, const swell::Sample& b) {
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.volume_fraction, b.volume_fraction);
  EXPECT_EQ(a.void_ratio, b.void_ratio);
  EXPECT_EQ(a.stress, b.stress);
  EXPECT_EQ(a.stress_static, b.stress_static);
  EXPECT_EQ(a.stress_kinetic, b.stress_kinetic);
  EXPECT_EQ(a.pressure, b.pressure);
  EXPECT_EQ(a.pressure_static, b.pressure_static);
  EXPECT_EQ(a.pressure_kinetic, b.pressure_kinetic);
  EXPECT_EQ(a.pressure_dimensionless, b.pressure_dimensionless);
  EXPECT_EQ(a.contacts, b.contacts);
  EXPECT_EQ(a.coordination, b.coordination);
  EXPECT_EQ(a.coordination_nonrattler, b.coordination_nonrattler);
  EXPECT_EQ(a.nonrattlers, b.nonrattlers);
  EXPECT_EQ(a.kinetic_energy, b.kinetic_energy);
  EXPECT_EQ(a.rotational_energy, b.rotational_energy);
  EXPECT_EQ(a.overlap_mean, b.overlap_mean);
  EXPECT_EQ(a.overlap_max, b.overlap_max);
  EXPECT_EQ(a.fraction_sliding, b.fraction_sliding);
  EXPECT_EQ(a.fraction_rolling_limit, b.fraction_rolling_limit);
  EXPECT_EQ(a.fraction_torsion_limit, b.fraction_torsion_limit);
  EXPECT_EQ(a.fraction_adhesive, b.fraction_adhesive);
  EXPECT_EQ(a.displacement_rms, b.displacement_rms);
  EXPECT_EQ(a.dt, b.dt);
}

TEST(Determinism, SameConfigGivesBitwiseIdenticalSamples) {
  const swell::Config config = config_with(small_system(), {"growth.target_volume_fraction=0.6", "disorder.speed=0.3"});
  swell::Simulation a(config), b(config);
  std::int64_t contacts = 0;
  for (int q = 0; !a.finished(); ++q) {
    a.step();
    b.step();
    if (q % 97 == 0 || a.finished()) {
      const swell::Sample sa = a.sample(), sb = b.sample();
      expect_same_sample(sa, sb);
      contacts = std::max(contacts, sa.contacts);
      if (HasFailure()) return;
    }
  }
  EXPECT_TRUE(b.finished());
  EXPECT_GT(contacts, 30) << "the comparison covered contacts";
  for (std::size_t k = 0; k < a.particles().size(); ++k) {
    ASSERT_EQ(a.particles().x[k], b.particles().x[k]);
    ASSERT_EQ(a.particles().wz[k], b.particles().wz[k]);
  }
}

TEST(Determinism, DifferentSeedGivesDifferentSamples) {
  const std::vector<std::string> base = {"growth.target_volume_fraction=0.3", "disorder.speed=0.3"};
  std::vector<std::string> other = base;
  other.push_back("disorder.seed=2");
  swell::Simulation a(config_with(small_system(), base)), b(config_with(small_system(), other));
  EXPECT_EQ(a.config().disorder.seed, 1u);
  EXPECT_EQ(b.config().disorder.seed, 2u);
  // Initial velocities differ already; the RMS speed (G2) is the same to round-off.
  const auto& pa = a.particles();
  const auto& pb = b.particles();
  std::size_t differ = 0;
  for (std::size_t k = 0; k < pa.size(); ++k) differ += pa.vx[k] != pb.vx[k];
  EXPECT_EQ(differ, pa.size());
  EXPECT_NEAR(a.sample().kinetic_energy, b.sample().kinetic_energy, 1e-12 * a.sample().kinetic_energy);
  for (int q = 0; q < 1000; ++q) {
    a.step();
    b.step();
  }
  const swell::Sample sa = a.sample(), sb = b.sample();
  EXPECT_NE(sa.kinetic_energy, sb.kinetic_energy);
  EXPECT_NE(sa.displacement_rms, sb.displacement_rms);
  EXPECT_NE(sa.stress_kinetic, sb.stress_kinetic);
  EXPECT_EQ(sa.time, sb.time) << "dt does not depend on the velocities (D3)";
}

TEST(Determinism, InitialVelocitiesHaveTheRmsSpeedAndNoMomentumG2) {
  const swell::Simulation sim(config_with(small_system(), {"disorder.speed=0.1"}));
  const auto& p = sim.particles();
  double sum_sq = 0, px = 0, py = 0, pz = 0, m = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    sum_sq += p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k];
    px += p.mass[k] * p.vx[k];
    py += p.mass[k] * p.vy[k];
    pz += p.mass[k] * p.vz[k];
    m += p.mass[k];
  }
  EXPECT_NEAR(std::sqrt(sum_sq / static_cast<double>(p.size())), 0.1, 1e-14);
  EXPECT_NEAR(std::sqrt(px * px + py * py + pz * pz) / m, 0.0, 1e-16);
  EXPECT_EQ(sim.sample().displacement_rms, 0.0) << "on the lattice sites";
}

}  // namespace

// Whole-Simulation dynamics on small systems: momentum conservation without background damping,
// free-particle damping A13, the growth law A14 with D3 and the exact landing on nu_max, and
// determinism (same config, same bits; another seed, other bits).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <set>
#include <string>
#include <vector>

#include <xsimd/xsimd.hpp>

#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/engine/stability.hpp"
#include "swell/kernels/reference.hpp"
#include "particles_compare.hpp"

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
  // factor. So the total momentum, zero after G2 (to ~eps of sum m|v|), stays zero up to the
  // rounding of the kicks, m_i (F inv_m_i dt/2) = F dt/2 (1 + O(eps)): each kick errs by eps of
  // its impulse, and the impulses of the whole run add up to a few times sum m|v| for this
  // damping-free gas, so |P| stays at ~10-100 eps sum m|v|; we allow 1e-13 of sum m|v|.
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
    ASSERT_LE(std::sqrt(px * px + py * py + pz * pz), 1e-13 * scale) << "step " << sim.step_count();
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
  // The time of the end inherits the rounding of the tracked nu through the shortened last step,
  // relative (6 eps per step) / ln(nu_max/nu0); see FixedTimeStepReplacesD3WhenGiven.
  EXPECT_NEAR(sim.time(), t_growth, 6.0 * kEps * static_cast<double>(steps) / std::log(nu_max / nu0) * t_growth);
  EXPECT_EQ(sim.phase(), swell::Phase::Done);
  // Done: further steps change nothing.
  const double t_end = sim.time();
  sim.step();
  EXPECT_EQ(sim.time(), t_end);
  EXPECT_EQ(sim.volume_fraction(), nu_max);
}

TEST(Growth, FixedTimeStepReplacesD3WhenGiven) {
  swell::Simulation sim(config_with(small_system(), {"growth.target_volume_fraction=0.08", "time.dt=2e-6"}));
  std::int64_t steps = 0;
  while (!sim.finished()) {
    sim.step();
    ++steps;
    if (!sim.finished()) {
      ASSERT_EQ(sim.dt(), 2e-6) << "step " << steps;
    } else {
      EXPECT_LE(sim.dt(), 2e-6) << "the last step is shortened";
      EXPECT_GT(sim.dt(), 0.0);
    }
  }
  EXPECT_EQ(sim.volume_fraction(), 0.08);
  const double t_growth = std::log(0.08 / sim.config().initial_volume_fraction()) / (3.0 * 20.0);
  // The tracked nu picks up a few roundings per step (exp, the cube, the product), ~4 eps; the
  // shortened last step converts its relative error into time as d(nu)/nu / (3 g), i.e. relative
  // to t_growth divided by 3 g t_growth = ln(nu_max/nu0) (0.32 here). Allow 6 eps per step.
  const double log_ratio = std::log(0.08 / sim.config().initial_volume_fraction());
  EXPECT_NEAR(sim.time(), t_growth, 6.0 * kEps * static_cast<double>(steps) / log_ratio * t_growth);
  EXPECT_EQ(steps, static_cast<std::int64_t>(std::ceil(t_growth / 2e-6 - 1e-9)));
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

TEST(Growth, TrackedSmallestRadiusIsTheSmallestRadiusBitForBit) {
  // The step takes the overlap check's smallest radius from the one tracked through the growth
  // factors, not from a scan of the radii: both must agree to the bit, with the radii spread
  // by the caller (who may change them between steps), in rows and in arrays.
  for (const bool rows : {true, false}) {
    swell::Simulation sim(config_with(small_system(), {"growth.target_volume_fraction=0.45"}));
    sim.set_particle_rows(rows);
    auto smallest = [&sim] {
      const auto& r = sim.particles().radius;
      return *std::min_element(r.begin(), r.end());
    };
    auto& p = sim.mutable_particles();
    const double a0 = p.radius[0], density = sim.config().system.density;
    for (std::size_t k = 0; k < p.size(); ++k)
      p.set_radius(k, a0 * (1.0 - 0.2 * static_cast<double>((37 * k + 11) % p.size()) / static_cast<double>(p.size())),
                   density);
    sim.refresh();
    ASSERT_LT(smallest(), a0);
    std::int64_t steps = 0;
    while (!sim.finished()) {
      sim.step();
      if (++steps % 50 == 0 || sim.finished()) {
        ASSERT_EQ(sim.export_state().min_radius, smallest()) << "step " << steps;
      }
    }
    if (rows) {
      EXPECT_GT(sim.row_steps(), 0) << "no step in rows";
    }
    // The caller shrinks one radius: the next step's check must see it.
    sim.mutable_particles().set_radius(5, 0.5 * smallest(), density);
    sim.set_phase(swell::Phase::Relaxation);
    sim.step();
    EXPECT_EQ(sim.export_state().min_radius, smallest());
  }
}

TEST(Growth, AStateWhoseSmallestRadiusIsNotItsRadiiIsRefused) {
  swell::Simulation sim(config_with(small_system(), {"growth.target_volume_fraction=0.2"}));
  for (int k = 0; k < 100; ++k) sim.step();
  swell::SimulationState state = sim.export_state();
  EXPECT_NO_THROW(swell::Simulation::from_state(sim.config(), sim.kernel(), state));
  state.particles.radius[3] *= 0.75;  // one particle shrunk, min_radius left as it was
  try {
    swell::Simulation::from_state(sim.config(), sim.kernel(), state);
    ADD_FAILURE() << "no std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("is not the smallest particle radius"));
  }
}

// ---------------------------------------------------------------------------------------------
// Determinism.

using swell_test::expect_same_sample;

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

// ---------------------------------------------------------------------------------------------
// Phases: mixing (G2) before growth.

TEST(Phases, MixingRunsAtConstantRadiusWithItsOwnDampingSwitch) {
  for (const bool damping : {false, true}) {
    const double t_mix = 0.005;
    swell::Simulation sim(config_with(small_system(), {"disorder.speed=0", "disorder.duration=" + std::to_string(t_mix),
                                                       std::string("disorder.damping=") + (damping ? "true" : "false"),
                                                       "growth.target_volume_fraction=0.1"}));
    ASSERT_EQ(sim.phase(), swell::Phase::Mixing);
    auto& p = sim.mutable_particles();
    for (std::size_t k = 0; k < p.size(); ++k) p.vx[k] = 0.02;  // a rigid drift: no contacts
    sim.refresh();
    const double a0 = sim.config().system.radius;
    while (sim.phase() == swell::Phase::Mixing) {
      sim.step();
      ASSERT_EQ(sim.particles().radius[0], a0) << "no growth while mixing";
      if (!damping) {
        ASSERT_EQ(sim.particles().vx[0], 0.02) << "damping off while mixing";
      }
    }
    EXPECT_NEAR(sim.time(), t_mix, 1e-12 * t_mix) << "the last mixing step is shortened to end at t_mix";
    EXPECT_EQ(sim.phase(), swell::Phase::Growth);
    if (damping) {
      EXPECT_LT(sim.particles().vx[0], 0.02);
    }
    const double v_start = sim.particles().vx[0];
    sim.step();
    EXPECT_GT(sim.particles().radius[0], a0);
    EXPECT_LT(sim.particles().vx[0], v_start) << "background damping is on during growth";
  }
}

// ---------------------------------------------------------------------------------------------
// Observables P1-P3, Z, Z*.

// 27 particles on the lattice at rest, spacing 0.025/12.
swell::Simulation lattice_at_rest() {
  return swell::Simulation(swell::parse_config("", {"system.n_per_side=3", "system.box_length=0.00625", "disorder.speed=0"}));
}

TEST(Observables, OnePairStressIsBranchTimesForceOverVolumeP1) {
  swell::Simulation sim = lattice_at_rest();
  auto& p = sim.mutable_particles();
  const double s = sim.lattice_spacing(), a = p.radius[0], delta = 2e-5, L = sim.config().system.box_length;
  ASSERT_EQ(p.id[1], 1);
  p.x[0] += s - 2 * a + delta;  // particle 0 now overlaps particle 1 (its +x neighbour) by delta
  sim.refresh();
  const swell::Sample smp = sim.sample();
  const double k1 = sim.config().contact.normal.k1;
  const double f_n = k1 * delta;  // first loading, at rest: the k1 line (N5), no dashpot
  const double V = L * L * L;
  // r_01 = -(2a - delta) x, F_01 = -f_n x: sigma_xx = (2a - delta) f_n / V, nothing else.
  const double sxx = (2 * a - delta) * f_n / V;
  EXPECT_EQ(smp.contacts, 1);
  EXPECT_NEAR(smp.stress_static[0], sxx, 1e-9 * sxx);
  for (std::size_t c = 1; c < 9; ++c) EXPECT_NEAR(smp.stress_static[c], 0.0, 1e-12 * sxx) << c;
  for (std::size_t c = 0; c < 9; ++c) EXPECT_EQ(smp.stress_kinetic[c], 0.0) << c;
  EXPECT_NEAR(smp.pressure_static, sxx / 3, 1e-9 * sxx);                            // P2
  EXPECT_EQ(smp.pressure, smp.pressure_static + smp.pressure_kinetic);
  EXPECT_NEAR(smp.pressure_dimensionless, smp.pressure * 2 * a / k1, 1e-12 * smp.pressure * 2 * a / k1);  // P3
  EXPECT_NEAR(smp.coordination, 2.0 / 27.0, 1e-15);
  EXPECT_EQ(smp.nonrattlers, 0);
  EXPECT_EQ(smp.coordination_nonrattler, 0.0);
  EXPECT_NEAR(smp.overlap_mean, delta / a, 1e-9 * delta / a);  // delta / d_ij, d_ij = a
  EXPECT_NEAR(smp.overlap_max, delta / a, 1e-9 * delta / a);
  EXPECT_EQ(smp.fraction_adhesive, 0.0);
  EXPECT_EQ(smp.fraction_sliding, 0.0);
  EXPECT_NEAR(smp.displacement_rms, (s - 2 * a + delta) / s / std::sqrt(27.0), 1e-12);
}

TEST(Observables, KineticStressUsesVelocitiesRelativeToTheMeanP1) {
  swell::Simulation sim = lattice_at_rest();
  auto& p = sim.mutable_particles();
  const double v = 0.04, w = 30.0, L = sim.config().system.box_length;
  p.vy[5] = v;
  p.wz[5] = w;
  sim.refresh();
  const swell::Sample smp = sim.sample();
  const double m = p.mass[5], N = 27.0;
  // sum_p m (v_p - <v>)^2 = m (v - v/N)^2 + (N - 1) m (v/N)^2 = m v^2 (N - 1)/N.
  const double syy = m * v * v * (N - 1) / N / (L * L * L);
  EXPECT_NEAR(smp.stress_kinetic[4], syy, 1e-12 * syy);
  EXPECT_NEAR(smp.pressure_kinetic, syy / 3, 1e-12 * syy);
  EXPECT_EQ(smp.stress_kinetic[0], 0.0);
  EXPECT_NEAR(smp.kinetic_energy, 0.5 * m * v * v, 1e-14 * m * v * v);
  EXPECT_NEAR(smp.rotational_energy, 0.5 * 0.4 * m * p.radius[5] * p.radius[5] * w * w, 1e-14 * m * 1e-6 * w * w);
  EXPECT_EQ(smp.contacts, 0);
}

TEST(Observables, CoordinationWithAndWithoutRattlers) {
  // Radii just above half the spacing: every particle touches its 6 lattice neighbours (n = 3, so
  // the 6 are distinct), 81 contacts, Z = 6. Then shrink the centre particle (id 13) so that it
  // touches nothing: it has 0 < 4 contacts, a rattler; its neighbours keep 5 each.
  swell::Simulation sim = lattice_at_rest();
  auto& p = sim.mutable_particles();
  const double s = sim.lattice_spacing(), rho = sim.config().system.density;
  for (std::size_t k = 0; k < p.size(); ++k) p.set_radius(k, 0.505 * s, rho);
  sim.refresh();
  swell::Sample smp = sim.sample();
  EXPECT_EQ(smp.contacts, 81);
  EXPECT_NEAR(smp.coordination, 6.0, 1e-15);
  EXPECT_EQ(smp.nonrattlers, 27);
  EXPECT_NEAR(smp.coordination_nonrattler, 6.0, 1e-15);
  EXPECT_NEAR(smp.overlap_max, 0.01 * s / (0.505 * s), 1e-9);
  ASSERT_EQ(p.id[13], 13);
  p.set_radius(13, 0.4 * s, rho);
  sim.refresh();
  smp = sim.sample();
  EXPECT_EQ(smp.contacts, 75);
  EXPECT_NEAR(smp.coordination, 150.0 / 27.0, 1e-14);
  EXPECT_EQ(smp.nonrattlers, 26);
  EXPECT_NEAR(smp.coordination_nonrattler, 150.0 / 26.0, 1e-14);
}

TEST(Safety, OverlapBeyondTheLimitThrowsNamingTheParticles) {
  swell::Simulation sim = lattice_at_rest();
  auto& p = sim.mutable_particles();
  const double s = sim.lattice_spacing(), a = p.radius[0];
  p.x[0] += s - 2 * a + 1.2 * a;  // overlap 1.2 a > safety.max_overlap = 1 (the default) of the smaller radius
  try {
    sim.refresh();
    ADD_FAILURE() << "no NumericalError";
  } catch (const swell::NumericalError& e) {
    EXPECT_THAT(e.what(), ::testing::AllOf(::testing::HasSubstr("between particles 0 and 1"),
                                           ::testing::HasSubstr("safety.max_overlap = 1 ")));
  }
}

TEST(Safety, OverlapBeyondTheLimitIsFoundWhereverThePairIsInTheList) {
  // The limit test first reduces all overlaps to their maximum (four vectors of W lanes, each
  // its own chain, then a tail): each particle in turn is pushed into its +x, +y or +z
  // neighbour, so that the offending pair is each of the lattice's 81 bonds in turn; its
  // positions in the pair list must have covered every lane of a vector, every one of the four
  // vectors, and the tail. (Not every lane of every vector: the 81 bonds fill 26 of the 32 such
  // places on an AVX-512 machine.)
  const std::size_t width = xsimd::batch<double>::size, block = 4 * width;
  std::set<std::size_t> lanes, vectors;
  bool tail = false;
  for (int axis = 0; axis < 3; ++axis) {
    for (std::size_t k = 0; k < 27; ++k) {
      swell::Simulation sim = lattice_at_rest();
      auto& p = sim.mutable_particles();
      // Every bond touches, well within the limit, so that all 81 are in the pair list (whose
      // skin is tiny for particles at rest).
      const double s = sim.lattice_spacing(), a = 0.5001 * s;
      for (std::size_t q = 0; q < p.size(); ++q) p.set_radius(q, a, sim.config().system.density);
      (axis == 0 ? p.x : axis == 1 ? p.y : p.z)[k] += s - 2 * a + 1.2 * a;
      EXPECT_THROW(sim.refresh(), swell::NumericalError) << "particle " << k << ", axis " << axis;
      const auto& overlap = sim.pair_results().overlap;
      const std::size_t m = overlap.size();
      for (std::size_t q = 0; q < m; ++q) {
        if (overlap[q] <= a) continue;
        if (q >= m / block * block) {
          tail = true;
        } else {
          lanes.insert(q % width);
          vectors.insert(q % block / width);
        }
      }
    }
  }
  EXPECT_EQ(lanes.size(), width);
  EXPECT_EQ(vectors.size(), 4u);
  EXPECT_TRUE(tail);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Fused kicks: Simulation::advance takes the steps step() takes, bit for bit.

// Mixing, growth and relaxation, so that advance() meets both phase ends.
swell::Config three_phases() {
  return config_with(small_system(), {"growth.target_volume_fraction=0.6", "disorder.speed=0.3",
                                      "disorder.duration=0.003", "relaxation.duration=0.003"});
}

TEST(Advance, FusedKicksGiveTheStepsOfStepBitForBit) {
  // One part, and every pair list split in two (the deferred kick then still adds the second
  // part's sums at the end of each step); on one thread (tests/test_threads.cpp has two).
  for (const bool split : {false, true}) {
    SCOPED_TRACE(split ? "split" : "one part");
    swell::Simulation single(three_phases()), fused(three_phases());
    for (swell::Simulation* s : {&single, &fused})
      if (split) s->set_split_pairs(0);
    int chunks = 0, phase_ends = 0;
    std::int64_t contacts = 0;
    while (!fused.finished()) {
      const swell::Phase before = fused.phase();
      fused.advance(97);
      ++chunks;
      phase_ends += fused.phase() != before ? 1 : 0;
      // A chunk ends after 97 steps or with the step that ends a phase.
      while (single.step_count() < fused.step_count()) {
        ASSERT_EQ(single.phase(), before) << "advance() went past the end of a phase";
        single.step();
      }
      ASSERT_EQ(single.phase(), fused.phase());
      swell_test::expect_bitwise_same(single.particles(), fused.particles());
      expect_same_sample(single.sample(), fused.sample());
      contacts = std::max(contacts, fused.sample().contacts);
      if (HasFailure()) return;
    }
    EXPECT_TRUE(single.finished());
    EXPECT_EQ(phase_ends, 3) << "mixing, growth and relaxation each ended a chunk";
    EXPECT_GT(chunks, 20);
    EXPECT_GT(contacts, 30) << "the comparison covered contacts";
  }
}

TEST(Advance, StopsAfterTheStepThatReachesTheTimeOrSeesTheStopFlag) {
  swell::Simulation sim(three_phases());
  sim.advance(40);
  EXPECT_EQ(sim.step_count(), 40);
  const double until = sim.time() + 10.5 * sim.next_dt();
  sim.advance(1000, until);
  EXPECT_GE(sim.time(), until);
  EXPECT_LT(sim.time() - sim.dt(), until) << "one step too many";
  std::atomic<int> stop{15};
  const std::int64_t steps = sim.step_count();
  sim.advance(1000, std::numeric_limits<double>::infinity(), &stop);
  EXPECT_EQ(sim.step_count(), steps + 1);
  sim.advance(0);
  EXPECT_EQ(sim.step_count(), steps + 2) << "at least one step";
}

TEST(Advance, NonFinitePositionFailsAtTheNextStepNamingTheParticle) {
  // A position made NaN between steps, the velocities finite: its pairs read as apart (a NaN
  // overlap is not > 0), so no force or velocity shows it; the next step's check of the new
  // positions must, in step() and in advance() alike.
  swell::Simulation base(config_with(small_system(), {}));
  base.advance(300);
  const std::size_t k = 5;
  base.mutable_particles().x[k] = std::numeric_limits<double>::quiet_NaN();
  const std::string expected = "step " + std::to_string(base.step_count() + 1) + ": particle " +
                               std::to_string(base.particles().id[k]) + " has a non-finite position or velocity";
  for (const bool fused : {false, true}) {
    swell::Simulation sim = base;
    try {
      if (fused)
        sim.advance(20);
      else
        for (int s = 0; s < 20; ++s) sim.step();
      ADD_FAILURE() << "no NumericalError, fused = " << fused;
    } catch (const swell::NumericalError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(expected)) << "fused = " << fused;
    }
  }
}

TEST(Advance, ParticlePropertiesSetByTheCallerAreCheckedBeforeTheNextStep) {
  // What the step's own checks cannot see: a negative radius would grow as a negative number,
  // a NaN mass or inverse inertia would reach the kicks, a repeated id would break every sum
  // in id order. The next step(), advance() or refresh() refuses them, naming the particle,
  // before changing anything.
  swell::Simulation base(config_with(small_system(), {}));
  base.advance(50);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::size_t k = 3;
  struct Spoil {
    std::string message;
    std::function<void(swell::Particles&)> apply;
  };
  const Spoil spoils[] = {
      {"radius = -", [&](swell::Particles& p) { p.radius[k] = -p.radius[k]; }},
      {"radius = 0 ", [&](swell::Particles& p) { p.radius[k] = 0.0; }},
      {"mass = nan", [&](swell::Particles& p) { p.mass[k] = nan; }},
      {"inv_mass = inf", [&](swell::Particles& p) { p.inv_mass[k] = inf; }},
      {"inv_inertia = nan", [&](swell::Particles& p) { p.inv_inertia[k] = nan; }},
      {"ids must be 0..", [&](swell::Particles& p) { p.id[k] = p.id[k - 1]; }},
  };
  for (const Spoil& spoil : spoils)
    for (const int how : {0, 1, 2}) {
      swell::Simulation sim = base;
      spoil.apply(sim.mutable_particles());
      try {
        if (how == 0) sim.step();
        if (how == 1) sim.advance(5);
        if (how == 2) sim.refresh();
        ADD_FAILURE() << "no invalid_argument: " << spoil.message << ", how = " << how;
      } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), ::testing::HasSubstr("particle 3 (id ")) << "how = " << how;
        EXPECT_THAT(e.what(), ::testing::HasSubstr(spoil.message)) << "how = " << how;
      }
      EXPECT_EQ(sim.step_count(), base.step_count());
      EXPECT_EQ(sim.time(), base.time());
    }
  // Put right, the run goes on.
  swell::Simulation sim = base;
  sim.mutable_particles().radius[k] *= -1.0;
  EXPECT_THROW(sim.step(), std::invalid_argument);
  sim.mutable_particles().radius[k] *= -1.0;
  sim.step();
  EXPECT_EQ(sim.step_count(), base.step_count() + 1);
}

TEST(Advance, NonFiniteVelocityFailsAtTheSameStepWithTheSameMessage) {
  // A velocity made NaN between steps (the check of a fused kick comes with the next step's
  // first half): advance() must fail where step() fails, naming the same step and particle.
  swell::Simulation base(three_phases());
  while (base.phase() == swell::Phase::Mixing) base.advance(1000);
  base.advance(300);
  ASSERT_EQ(base.phase(), swell::Phase::Growth);
  const std::size_t k = 17;
  base.mutable_particles().vy[k] = std::numeric_limits<double>::quiet_NaN();
  const std::string expected = "step " + std::to_string(base.step_count() + 1) + ": particle " +
                               std::to_string(base.particles().id[k]) + " has a non-finite position or velocity";
  auto message = [](auto&& run) -> std::string {
    try {
      run();
    } catch (const swell::NumericalError& e) {
      return e.what();
    }
    return "no NumericalError";
  };
  swell::Simulation single = base, fused = base;
  const std::string by_step = message([&] {
    for (int s = 0; s < 10; ++s) single.step();
  });
  const std::string by_advance = message([&] { fused.advance(10); });
  EXPECT_THAT(by_step, ::testing::HasSubstr(expected));
  EXPECT_EQ(by_advance, by_step);
}

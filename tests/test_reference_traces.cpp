// Reproduces the MercuryDPM head-on collision traces in tests/data/mercury (see the README there):
// two equal spheres start just touching, integrated here with velocity Verlet (half kick, drift,
// force at the new positions with the half-step velocities, half kick) around
// swell::kernels::reference::contact. Row by row: time, overlap, delta_max and the force on
// particle 0, and the same number of contact rows (the same sequence of branches: separation for
// vn = 0.02 and 0.3, sticking for vn = 0.1).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "swell/kernels/params.hpp"
#include "swell/kernels/reference.hpp"

namespace {

namespace ref = swell::kernels::reference;
using ref::Vec3;

constexpr double kPi = 3.14159265358979323846;

struct Trace {
  std::map<std::string, std::string> header;  // key=value pairs of the first line
  std::vector<std::array<double, 12>> rows;   // t, overlap, maxOverlap, F0xyz, T0xyz, T1xyz
};

Trace read_trace(const std::string& name) {
  const std::string path = std::string(SWELL_TEST_DATA) + "/mercury/" + name;
  std::ifstream in(path);
  Trace trace;
  if (!in) {
    ADD_FAILURE() << "cannot open " << path;
    return trace;
  }
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (first) {
        std::istringstream s(line.substr(1));
        std::string token;
        while (s >> token) {
          // "mur=mu0=0.1" names two keys with one value.
          std::vector<std::string> parts;
          std::size_t start = 0, eq;
          while ((eq = token.find('=', start)) != std::string::npos) {
            parts.push_back(token.substr(start, eq - start));
            start = eq + 1;
          }
          if (parts.empty()) continue;
          for (const auto& key : parts) trace.header[key] = token.substr(start);
        }
      }
      first = false;
      continue;
    }
    std::istringstream s(line);
    std::array<double, 12> row{};
    for (double& v : row) s >> v;
    EXPECT_FALSE(s.fail()) << path << ": " << line;
    trace.rows.push_back(row);
  }
  return trace;
}

double header_value(const Trace& t, const std::string& key) {
  const auto it = t.header.find(key);
  if (it == t.header.end()) {
    ADD_FAILURE() << "header has no " << key;
    return 0.0;
  }
  return std::stod(it->second);
}

// The parameters of the run, read from the header of the file.
swell::kernels::ContactParams params_of(const Trace& t) {
  swell::kernels::ContactParams p;
  p.normal.k2_hat = header_value(t, "k2");
  p.normal.k1 = header_value(t, "k1");
  p.normal.kc = header_value(t, "kc");
  p.normal.phi_f = header_value(t, "phif");
  p.normal.gamma = header_value(t, "gn");
  p.sliding.k = header_value(t, "kt");
  p.rolling.k = header_value(t, "kr");
  p.torsion.k = header_value(t, "k0");
  p.sliding.gamma = header_value(t, "gt");
  p.rolling.gamma = header_value(t, "gr");
  p.torsion.gamma = header_value(t, "g0");
  p.sliding.mu_static = p.sliding.mu_dynamic = header_value(t, "mu");
  p.rolling.mu_static = p.rolling.mu_dynamic = header_value(t, "mur");
  p.torsion.mu_static = p.torsion.mu_dynamic = header_value(t, "mu0");
  return p;
}

struct Integrated {
  std::vector<std::array<double, 12>> rows;  // our rows, same layout
  bool separated = false;                    // the step after the last row had no overlap
};

// The two-sphere head-on setup of the README, for `rows` contact rows plus `extra` steps.
Integrated integrate(const Trace& trace, std::size_t max_rows, std::int64_t extra_steps) {
  const auto p = params_of(trace);
  const double a = header_value(trace, "a"), rho = header_value(trace, "rho"), vn = header_value(trace, "vn");
  const double m = rho * 4.0 / 3.0 * kPi * a * a * a, inertia = 0.4 * m * a * a;
  // D3 with the file's n_c = 50: t_c of D1 for k2_hat and m_ij = m/2, evaluated in double as
  // MercuryDPM does; the header prints it to 7 digits (checked below).
  const double m_ij = 0.5 * m, eta = p.normal.gamma / (2.0 * m_ij);
  const double dt = kPi / std::sqrt(p.normal.k2_hat / m_ij - eta * eta) / 50.0;
  Vec3 x[2] = {Vec3::Zero(), Vec3(2.0 * a, 0, 0)}, v[2] = {Vec3(0.5 * vn, 0, 0), Vec3(-0.5 * vn, 0, 0)};
  Vec3 w[2] = {Vec3::Zero(), Vec3::Zero()};
  Vec3 f = Vec3::Zero(), q0 = Vec3::Zero(), q1 = Vec3::Zero();
  ref::History h;
  Integrated out;
  double t = 0.0;
  std::int64_t after = 0;
  for (std::int64_t n = 1;; ++n) {
    for (int k = 0; k < 2; ++k) {
      v[k] += (k == 0 ? f : Vec3(-f)) / m * (0.5 * dt);
      w[k] += (k == 0 ? q0 : q1) / inertia * (0.5 * dt);
      x[k] += v[k] * dt;
    }
    const ref::Result r = ref::contact(ref::Body{v[0], w[0], a}, ref::Body{v[1], w[1], a}, x[0] - x[1], h, p, dt);
    f = r.force_i;
    q0 = r.torque_i;
    q1 = r.torque_j;
    for (int k = 0; k < 2; ++k) {
      v[k] += (k == 0 ? f : Vec3(-f)) / m * (0.5 * dt);
      w[k] += (k == 0 ? q0 : q1) / inertia * (0.5 * dt);
    }
    t = static_cast<double>(n) * dt;
    if (out.rows.size() < max_rows) {
      if (!r.touching) {
        out.separated = true;
        return out;
      }
      out.rows.push_back({t, r.overlap, h.max_overlap, f.x(), f.y(), f.z(), q0.x(), q0.y(), q0.z(), q1.x(), q1.y(), q1.z()});
    } else {
      if (!r.touching) {
        out.separated = true;
        return out;
      }
      if (++after > extra_steps) return out;
    }
  }
}

// Tolerance: the file prints 7 significant digits (%.6e), a rounding error of at most 5e-7 of
// the value; we allow 1e-6 relative. Values that pass through zero (the force changes sign on
// unloading) are printed with their own 7 digits, but our value carries the round-off of the
// terms that cancel: the README expects agreement to 1e-9 relative of the force, so the
// absolute floor is 1e-9 of the largest value of the column.
constexpr double kRelative = 1e-6;
constexpr double kFloor = 1e-9;

void expect_trace(const std::string& name, bool sticks) {
  SCOPED_TRACE(name);
  const Trace trace = read_trace(name);
  ASSERT_GT(trace.rows.size(), 10u);
  // The README's setup, as recorded in the header.
  EXPECT_EQ(header_value(trace, "a"), 1e-3);
  EXPECT_EQ(header_value(trace, "rho"), 2000.0);
  EXPECT_EQ(header_value(trace, "vt"), 0.0);
  const auto p = params_of(trace);
  {
    const double a = 1e-3, m_ij = 0.5 * 2000.0 * 4.0 / 3.0 * kPi * a * a * a, eta = p.normal.gamma / (2 * m_ij);
    const double dt = kPi / std::sqrt(p.normal.k2_hat / m_ij - eta * eta) / 50.0;
    EXPECT_NEAR(dt, header_value(trace, "dt"), 0.5e-6 * 1e-5) << "dt = t_c/50 agrees with the header's 7 digits";
  }
  const std::size_t n_rows = trace.rows.size();
  // For a sticking pair, go on for ten times as long as the file and see it stay in contact.
  const Integrated ours = integrate(trace, n_rows, sticks ? static_cast<std::int64_t>(10 * n_rows) : 1);
  ASSERT_EQ(ours.rows.size(), n_rows) << "contact rows (the pair separated early)";
  if (sticks) {
    EXPECT_FALSE(ours.separated) << "the pair should stick";
  } else {
    EXPECT_TRUE(ours.separated) << "the pair should separate right after the file's last row";
  }
  std::array<double, 12> column_max{};
  for (const auto& row : trace.rows)
    for (std::size_t c = 0; c < 12; ++c) column_max[c] = std::max(column_max[c], std::abs(row[c]));
  const char* names[] = {"t", "overlap", "maxOverlap", "F0x"};
  int reported = 0;
  for (std::size_t k = 0; k < n_rows; ++k) {
    for (std::size_t c = 0; c < 4; ++c) {
      const double expected = trace.rows[k][c], actual = ours.rows[k][c];
      const double tolerance = kRelative * std::abs(expected) + kFloor * column_max[c];
      if (std::abs(actual - expected) > tolerance && reported++ < 20)
        ADD_FAILURE() << "row " << k << " " << names[c] << ": ours " << actual << ", MercuryDPM " << expected
                      << ", difference " << actual - expected << " > " << tolerance;
    }
    // Head-on, no rotation: no other components, in the file and here.
    for (std::size_t c = 4; c < 12; ++c) {
      EXPECT_EQ(trace.rows[k][c], 0.0);
      EXPECT_EQ(ours.rows[k][c], 0.0);
    }
  }
  EXPECT_EQ(reported, 0) << "rows differing from MercuryDPM";
}

TEST(MercuryTrace, SlowImpactBelowDeltaStarSeparates) { expect_trace("pair_vn0.02.txt", false); }
TEST(MercuryTrace, MediumImpactSticksInTheAdhesiveWell) { expect_trace("pair_vn0.1.txt", true); }
TEST(MercuryTrace, FastImpactCappedAtDeltaStarSeparates) { expect_trace("pair_vn0.3.txt", false); }

TEST(MercuryTrace, BranchesOfTheTracesAreTheExpectedOnes) {
  // The file's own story (README table): delta_max of the slow impact stays below delta*, the
  // fast one is capped at delta* = k2/(k2 - k1) phi_f a = 6.25e-5 while the overlap goes beyond.
  const double delta_star = 100.0 / 80.0 * 0.05 * 1e-3;
  double slow = 0, fast = 0, fast_overlap = 0;
  for (const auto& row : read_trace("pair_vn0.02.txt").rows) slow = std::max(slow, row[2]);
  for (const auto& row : read_trace("pair_vn0.3.txt").rows) {
    fast = std::max(fast, row[2]);
    fast_overlap = std::max(fast_overlap, row[1]);
  }
  EXPECT_LT(slow, delta_star);
  EXPECT_NEAR(fast, delta_star, 0.5e-6 * delta_star);
  EXPECT_GT(fast_overlap, 1.5 * delta_star);
}

}  // namespace

// The template law (SIMD batches and the scalar remainder) against the plain reference:
// random contacts that reach every branch, and a dense-packing trajectory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/kernels/contact_loop.hpp"
#include "swell/kernels/lanes.hpp"
#include "swell/kernels/packed.hpp"
#include "swell/kernels/reference.hpp"
#include "swell/kernels/touching_list.hpp"

using namespace swell;
using namespace swell::kernels;

namespace {

struct Arrays {
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, r;
  std::vector<std::int32_t> i, j;
  std::vector<double> h[10];
  std::vector<double> out[11];
  std::vector<std::uint8_t> flags;
  ParticleView particles() const {
    return {x.data(), y.data(), z.data(), vx.data(), vy.data(), vz.data(), wx.data(), wy.data(), wz.data(), r.data()};
  }
  PairView pairs() const { return {i.data(), j.data()}; }
};

// `loop` on blocked copies of a's history and results (the layout the loops read and write,
// kernels/arrays.hpp), copied back into a's columns after it.
template <class Loop>
void on_blocks(Arrays& a, Loop loop) {
  const std::size_t m = a.flags.size();
  std::vector<double, xsimd::aligned_allocator<double, 64>> history(blocked_size(m)), results(blocked_size(m));
  for (std::size_t k = 0; k < m; ++k)
    for (std::size_t f = 0; f < kBlockFields; ++f)
      history[blocked_index(k, f)] = a.h[f][k], results[blocked_index(k, f)] = a.out[f][k];
  loop(blocked_history(history.data()), blocked_results(results.data(), a.out[10].data(), a.flags.data()));
  for (std::size_t k = 0; k < m; ++k)
    for (std::size_t f = 0; f < kBlockFields; ++f)
      a.h[f][k] = history[blocked_index(k, f)], a.out[f][k] = results[blocked_index(k, f)];
}
void reference_loop(Arrays& a, std::size_t begin, std::size_t end, const ContactParams& p, double dt) {
  on_blocks(a, [&](const HistoryView& h, const PairResultView& r) {
    reference::contact_loop(a.particles(), a.pairs(), h, r, begin, end, 1.0, p, dt);
  });
}
void simd_loop(SimdArch arch, Arrays& a, const ParticleView& particles, std::size_t begin, std::size_t end,
               const ContactParams& p, double dt) {
  on_blocks(a, [&](const HistoryView& h, const PairResultView& r) {
    contact_loop_simd(arch, particles, a.pairs(), h, r, begin, end, 1.0, p, dt);
  });
}
void stress(Arrays& a, std::size_t m, double* sum9) {
  on_blocks(a, [&](const HistoryView&, const PairResultView& r) {
    reference::stress_sum(a.particles(), a.pairs(), r, 0, m, 1.0, sum9);
  });
}

// Pairs of their own two particles each, in a box of side 1 (some across the boundary),
// with overlaps, histories and velocities drawn so that every branch of the law occurs.
Arrays random_contacts(std::size_t m, const ContactParams& p, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto sym = [&] { return 2.0 * u(rng) - 1.0; };
  Arrays a;
  for (auto* v : {&a.x, &a.y, &a.z, &a.vx, &a.vy, &a.vz, &a.wx, &a.wy, &a.wz, &a.r}) v->resize(2 * m);
  for (auto& v : a.h) v.resize(m);
  for (auto& v : a.out) v.resize(m);
  a.flags.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = 2 * k, j = 2 * k + 1;
    a.i.push_back(static_cast<std::int32_t>(i));
    a.j.push_back(static_cast<std::int32_t>(j));
    a.r[i] = 1e-3 * (0.8 + 0.4 * u(rng));
    a.r[j] = 1e-3 * (0.8 + 0.4 * u(rng));
    const double d_ij = 2 * a.r[i] * a.r[j] / (a.r[i] + a.r[j]);
    const double delta_star = p.normal.k2_hat / (p.normal.k2_hat - p.normal.k1) * p.normal.phi_f * d_ij;
    const int kind = static_cast<int>(k % 6);
    double delta = 0, max_overlap = 0;
    switch (kind) {
      case 0: delta = -0.2 * delta_star * u(rng); max_overlap = delta_star * u(rng); break;  // apart
      case 1: delta = delta_star * u(rng); max_overlap = delta * u(rng); break;              // loading
      case 2: max_overlap = delta_star * u(rng); delta = max_overlap * u(rng); break;         // unloading / adhesive
      case 3: delta = delta_star * (1 + u(rng)); max_overlap = delta_star; break;             // beyond delta*
      case 4: delta = 1e-12 * delta_star * u(rng); max_overlap = 0; break;                    // delta -> 0+
      default: max_overlap = delta_star * (0.5 + 0.5 * u(rng)); delta = 0.05 * max_overlap * u(rng); break;  // adhesive limit
    }
    std::vector<double> n = {sym(), sym(), sym()};
    const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const double dist = a.r[i] + a.r[j] - delta;
    a.x[j] = u(rng), a.y[j] = u(rng), a.z[j] = u(rng);
    // Every other pair is placed across the periodic boundary (unwrapped coordinates).
    const double shift = (k % 2) ? 1.0 : 0.0;
    a.x[i] = a.x[j] + dist * n[0] / nn + shift;
    a.y[i] = a.y[j] + dist * n[1] / nn - shift;
    a.z[i] = a.z[j] + dist * n[2] / nn;
    const double speed = (k % 7 == 0) ? 1.0 : 0.05;  // fast separations give F_N = 0
    for (auto* v : {&a.vx, &a.vy, &a.vz}) (*v)[i] = speed * sym(), (*v)[j] = speed * sym();
    for (auto* v : {&a.wx, &a.wy, &a.wz}) (*v)[i] = 50 * sym(), (*v)[j] = 50 * sym();
    a.h[0][k] = max_overlap;
    // Springs from tiny (sticking) to large (at the Coulomb limit).
    const double spring = std::pow(10.0, -9 + 5 * u(rng));
    for (int c = 1; c < 10; ++c) a.h[static_cast<std::size_t>(c)][k] = spring * sym();
    // Every third pair's sliding and rolling springs lie near the tangent plane, as a step
    // leaves them, tilted out of it so that e = (n . xi)^2 / |xi|^2 spans 1e-14 to 1e-4: both
    // sides of the bound (1e-6) below which S1 takes its series form instead of the exact one.
    if (k % 3 == 0)
      for (std::size_t c : {1, 4}) {
        double s[3] = {a.h[c][k], a.h[c + 1][k], a.h[c + 2][k]};
        const double along = (s[0] * n[0] + s[1] * n[1] + s[2] * n[2]) / (nn * nn);
        for (int e = 0; e < 3; ++e) s[e] -= along * n[static_cast<std::size_t>(e)];
        const double length = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
        const double tilt = length * std::pow(10.0, -7 + 5 * u(rng)) / nn;
        for (int e = 0; e < 3; ++e) a.h[c + static_cast<std::size_t>(e)][k] = s[e] + tilt * n[static_cast<std::size_t>(e)];
      }
    // Some sliding springs shrunk to 1e-149-1e-144, their squared lengths to 1e-298-1e-288: the
    // product that the law's shared reciprocal inverts underflows, and those lanes divide alone.
    if (k % 11 == 5)
      for (std::size_t c : {1, 2, 3}) a.h[c][k] *= 1e-140;
  }
  return a;
}

double rel_diff(double a, double b, double scale) { return std::abs(a - b) / std::max({std::abs(a), std::abs(b), scale}); }

// Row k of groups of arrays (vectors of `widths` components) agree to 1e-12 relative to the
// group's magnitude; a component far below its vector's size is compared against 1e-3 of it.
template <std::size_t N>
void compare_rows(const std::vector<double> (&a)[N], const std::vector<double> (&b)[N], std::size_t k,
                  std::initializer_list<int> widths, const char* what) {
  std::size_t first = 0;
  for (int width : widths) {
    double scale = 0;
    for (int c = 0; c < width; ++c) scale = std::max(scale, std::abs(a[first + static_cast<std::size_t>(c)][k]));
    for (int c = 0; c < width; ++c) {
      const std::size_t q = first + static_cast<std::size_t>(c);
      EXPECT_LE(rel_diff(a[q][k], b[q][k], scale * 1e-3 + 1e-300), 1e-12)
          << what << " " << q << " pair " << k << ": " << a[q][k] << " vs " << b[q][k];
    }
    first += static_cast<std::size_t>(width);
  }
}

void expect_same(Arrays& ref, Arrays& simd, std::size_t m) {
  for (std::size_t k = 0; k < m; ++k) {
    ASSERT_EQ(ref.flags[k], simd.flags[k]) << "pair " << k;
    // Results: three 3-vectors, then f_n and delta. History: delta_max, then three springs.
    compare_rows(ref.out, simd.out, k, {3, 3, 3, 1, 1}, "result");
    compare_rows(ref.h, simd.h, k, {1, 3, 3, 3}, "history");
  }
  // Per-contact stress contributions r_ij (x) F_ij, summed.
  double s_ref[9] = {}, s_simd[9] = {};
  stress(ref, m, s_ref);
  stress(simd, m, s_simd);
  double scale = 0;
  for (double v : s_ref) scale = std::max(scale, std::abs(v));
  for (int c = 0; c < 9; ++c) EXPECT_LE(std::abs(s_ref[c] - s_simd[c]), 1e-12 * scale);
}

ContactParams paper_params() {
  ContactParams p;  // paper defaults, with friction that makes the limits reachable
  p.sliding.mu_static = 0.5, p.sliding.mu_dynamic = 0.4;
  p.rolling.mu_static = 0.1, p.rolling.mu_dynamic = 0.08;
  p.torsion.mu_static = 0.1, p.torsion.mu_dynamic = 0.1;
  return p;
}

// How many touching pairs' sliding springs S1 rotates by its series (e <= 1e-6) and how many
// by the exact form, from the pairs' normals in the box of side 1.
std::pair<int, int> rotation_forms(const Arrays& a, std::size_t m) {
  int series = 0, exact = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const auto i = static_cast<std::size_t>(a.i[k]), j = static_cast<std::size_t>(a.j[k]);
    double b[3] = {a.x[i] - a.x[j], a.y[i] - a.y[j], a.z[i] - a.z[j]};
    for (double& c : b) c -= std::nearbyint(c);
    const double d = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    const double s = (b[0] * a.h[1][k] + b[1] * a.h[2][k] + b[2] * a.h[3][k]) / d;
    const double length = a.h[1][k] * a.h[1][k] + a.h[2][k] * a.h[2][k] + a.h[3][k] * a.h[3][k];
    if (d >= a.r[i] + a.r[j] || length == 0) continue;
    (s * s / length <= 1e-6 ? series : exact) += 1;
  }
  return {series, exact};
}

void compare_arch(SimdArch arch, const ContactParams& p, std::size_t m) {
  Arrays ref = random_contacts(m, p, 42);
  Arrays simd = ref;
  // Both forms of S1 are compared; the series on many pairs near its bound.
  const auto [series, exact] = rotation_forms(ref, m);
  EXPECT_GT(series, static_cast<int>(m) / 20);
  EXPECT_GT(exact, static_cast<int>(m) / 20);
  const double dt = 4.5e-6;
  reference_loop(ref, 0, m, p, dt);
  simd_loop(arch, simd, simd.particles(), 0, m, p, dt);
  // Every branch was reached.
  int touching = 0, apart = 0, sliding = 0, sticking = 0, rolling = 0, torsion = 0, adhesive = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const auto f = ref.flags[k];
    (f & kTouching) ? ++touching : ++apart;
    if (f & kTouching) (f & kSliding) ? ++sliding : ++sticking;
    rolling += (f & kRollingLimit) ? 1 : 0;
    torsion += (f & kTorsionLimit) ? 1 : 0;
    adhesive += (f & kAdhesive) ? 1 : 0;
  }
  EXPECT_GT(apart, 0);
  EXPECT_GT(sliding, 0);
  EXPECT_GT(sticking, 0);
  EXPECT_GT(rolling, 0);
  EXPECT_GT(torsion, 0);
  EXPECT_GT(adhesive, 0);
  expect_same(ref, simd, m);
}

}  // namespace

TEST(SimdKernel, MatchesReferenceOnEveryBranchBestArch) {
  // 1003 pairs: full batches plus a remainder for every width (2, 4, 8).
  compare_arch(SimdArch::Best, paper_params(), 1003);
}

TEST(SimdKernel, MatchesReferenceAvx2AndAvx512) {
  for (SimdArch arch : {SimdArch::Avx2, SimdArch::Avx512}) {
    if (!simd_available(arch)) continue;
    SCOPED_TRACE(simd_name(arch));
    compare_arch(arch, paper_params(), 1001);
  }
}

TEST(SimdKernel, MatchesReferenceWithOptionsAndLinearSpring) {
  ContactParams p = paper_params();
  p.lever = Lever::HalfEffectiveDiameter;
  p.coulomb = CoulombNormalForce::Absolute;
  compare_arch(SimdArch::Best, p, 517);
  Arrays ref = random_contacts(99, p, 7);  // geometry drawn with the hysteretic delta*
  p.normal.k1 = p.normal.k2_hat;            // then evaluated with the N1 linear branch
  Arrays simd = ref;
  reference_loop(ref, 0, 99, p, 1e-6);
  simd_loop(SimdArch::Best, simd, simd.particles(), 0, 99, p, 1e-6);
  expect_same(ref, simd, 99);
}

namespace {
double max_position_difference(const Simulation& a, const Simulation& b) {
  double d = 0;
  for (std::size_t k = 0; k < a.particles().size(); ++k) {
    d = std::max(d, std::abs(a.particles().x[k] - b.particles().x[k]));
    d = std::max(d, std::abs(a.particles().y[k] - b.particles().y[k]));
    d = std::max(d, std::abs(a.particles().z[k] - b.particles().z[k]));
  }
  return d;
}
}  // namespace

TEST(SimdKernel, DensePackingTrajectoryFollowsTheReference) {
  // A dense N = 216 packing (grown fast to nu = 0.64 with the SIMD kernel), then 10^4 steps of
  // relaxation with each kernel from the same state.
  const Config c = parse_config("", {"system.n_per_side=6", "system.box_length=0.0125", "growth.rate=0.2",
                                     "growth.target_volume_fraction=0.64", "relaxation.duration=10.0",
                                     "sliding.mu=0.5"});
  Simulation grown(c, KernelKind::Simd);
  while (grown.phase() == Phase::Growth) grown.step();
  for (int s = 0; s < 20000; ++s) grown.step();  // settle at constant radius
  ASSERT_GT(grown.sample().coordination, 5.0) << "not a dense packing";
  Simulation ref = grown, simd = grown, nudged = grown;
  ref.set_kernel(KernelKind::Reference);
  simd.set_kernel(KernelKind::Simd);
  nudged.set_kernel(KernelKind::Reference);
  // The sensitivity of this trajectory to round-off: one particle moved by one ulp.
  nudged.mutable_particles().x[0] = std::nextafter(nudged.particles().x[0], 1.0);
  for (int s = 0; s < 10000; ++s) {
    ref.step();
    simd.step();
    nudged.step();
  }
  ASSERT_EQ(ref.phase(), Phase::Relaxation);
  const double radius = ref.sample().radius;
  const double simd_diff = max_position_difference(ref, simd);
  const double ulp_diff = max_position_difference(ref, nudged);
  // The kernels differ by a few ulps per contact and step (the branch test above); in a stable
  // packing that round-off does not grow exponentially. Bound: the SIMD trajectory stays within
  // 1e-10 radii of the reference, and within 100 times what a single 1-ulp displacement causes
  // (the intrinsic round-off sensitivity of this trajectory), whichever is larger.
  EXPECT_LE(simd_diff, std::max(1e-10 * radius, 100.0 * ulp_diff))
      << "simd " << simd_diff << ", one-ulp perturbation " << ulp_diff << ", radius " << radius;
  const Sample a = ref.sample(), b = simd.sample(), u = nudged.sample();
  EXPECT_EQ(a.contacts, b.contacts);
  EXPECT_LE(std::abs(a.pressure - b.pressure), std::max(1e-12 * std::abs(a.pressure), 100.0 * std::abs(a.pressure - u.pressure)));
  std::printf("dense trajectory: simd-reference %.3g, 1-ulp perturbation %.3g (radius %.3g), p %.6g Z %.3f ekin %.3g\n",
              simd_diff, ulp_diff, radius, a.pressure, a.coordination, a.kinetic_energy);
}

TEST(SimdKernel, SparseBatchesAreDeferredAndGiveEachPairItsOwnBits) {
  // Few touching pairs among many apart (the loose packing's candidates): batches with fewer than
  // half their lanes touching are reset and computed later in full batches. Against the
  // reference to 1e-12, and bitwise against each pair computed alone (the scalar path), with the
  // particles gathered and packed: a pair's result must not depend on its batch.
  const ContactParams p = paper_params();
  const std::size_t m = 203;
  Arrays base = random_contacts(m, p, 5);
  std::size_t touching = 0;
  for (std::size_t k = 0; k < m; ++k)
    if (k % 5 != 0) base.x[2 * k] += 0.1;  // apart, with the old history left in place
  Arrays ref = base;
  reference_loop(ref, 0, m, p, 1e-6);
  for (std::size_t k = 0; k < m; ++k) touching += (ref.flags[k] & kTouching) ? 1 : 0;
  ASSERT_GT(touching, 30u);
  Arrays alone = base;
  for (std::size_t k = 0; k < m; ++k)
    simd_loop(SimdArch::Best, alone, alone.particles(), k, k + 1, p, 1e-6);
  for (bool packed : {false, true}) {
    Arrays simd = base;
    std::vector<double, xsimd::aligned_allocator<double, 64>> buffer(kPackedStride * simd.x.size());
    ParticleView view = simd.particles();
    if (packed) {
      pack_particles(view, simd.x.size(), buffer.data());
      view.packed = buffer.data();
    }
    simd_loop(SimdArch::Best, simd, view, 0, m, p, 1e-6);
    expect_same(ref, simd, m);
    for (std::size_t k = 0; k < m; ++k) {
      ASSERT_EQ(simd.flags[k], alone.flags[k]) << "pair " << k;
      for (std::size_t f = 0; f < 11; ++f) ASSERT_EQ(simd.out[f][k], alone.out[f][k]) << "result " << f << " pair " << k;
      for (std::size_t f = 0; f < 10; ++f) ASSERT_EQ(simd.h[f][k], alone.h[f][k]) << "history " << f << " pair " << k;
    }
  }
}

TEST(TouchingList, VectorScanListsThePairsInContactInOrderForAnyRange) {
  // Flags with every bit pattern, touching or not at random (runs of both, too), over ranges
  // that start and end inside and across the 16-flag blocks of the vector scan.
  std::mt19937 rng(5);
  std::vector<std::uint8_t> flags(301);
  for (std::size_t q = 0; q < flags.size(); ++q)
    flags[q] = static_cast<std::uint8_t>(q < 40 ? 0xFF : q < 80 ? 0xFE : rng() & 0xFF);
  for (const auto& [begin, end] : std::vector<std::pair<std::size_t, std::size_t>>{
           {0, 301}, {0, 0}, {3, 3}, {5, 20}, {16, 32}, {17, 300}, {100, 115}, {7, 301}}) {
    std::vector<std::int32_t> expected;
    for (std::size_t q = begin; q < end; ++q)
      if (flags[q] & kTouching) expected.push_back(static_cast<std::int32_t>(q));
    std::vector<std::int32_t> fast(end - begin + kTouchingListSlack, -1), plain = fast;
    const std::size_t n_fast = list_touching(flags.data(), begin, end, fast.data());
    const std::size_t n_plain = list_touching_scalar(flags.data(), begin, end, plain.data());
    ASSERT_EQ(n_fast, expected.size()) << begin << ".." << end;
    ASSERT_EQ(n_plain, expected.size()) << begin << ".." << end;
    fast.resize(n_fast), plain.resize(n_plain);
    EXPECT_EQ(fast, expected) << begin << ".." << end;
    EXPECT_EQ(plain, expected) << begin << ".." << end;
  }
}

TEST(SimdKernel, BatchesOfApartPairsAreResetLikeTheReference) {
  // The first 24 pairs (three 8-lane batches) and the last 5 (the remainder after 7 batches of
  // 8, computed in one staged batch) are moved apart, with their old history left in place: the
  // fast path for all-apart batches must give the reference's result (N8).
  const ContactParams p = paper_params();
  Arrays ref = random_contacts(61, p, 11);
  auto apart = [](std::size_t k) { return k < 24 || k >= 56; };
  for (std::size_t k = 0; k < 61; ++k)
    if (apart(k)) ref.x[2 * k] += 0.1;
  Arrays simd = ref;
  reference_loop(ref, 0, 61, p, 1e-6);
  simd_loop(SimdArch::Best, simd, simd.particles(), 0, 61, p, 1e-6);
  for (std::size_t k = 0; k < 61; ++k) {
    if (!apart(k)) continue;
    EXPECT_EQ(simd.flags[k], kApartZeroed);
    for (const auto& h : simd.h) EXPECT_EQ(h[k], 0.0);
  }
  expect_same(ref, simd, 61);
  // A second pass with the pairs farther apart: the marked batches skip all but their overlaps,
  // which must be the new ones; the results and history they skip are the zeros already there.
  for (Arrays* a : {&ref, &simd})
    for (std::size_t k = 0; k < 61; ++k)
      if (apart(k)) a->x[2 * k] += 0.05;
  reference_loop(ref, 0, 61, p, 1e-6);
  simd_loop(SimdArch::Best, simd, simd.particles(), 0, 61, p, 1e-6);
  expect_same(ref, simd, 61);
}

TEST(SimdKernel, ACallThatStartsInsideABlockMatchesTheReference) {
  // The history and results are blocked by eight pairs (kernels/arrays.hpp), so a batch must
  // start at a multiple of its width: pairs [5, 203) take their first three alone, the rest in
  // batches. Pairs before 5 are left as they were.
  const ContactParams p = paper_params();
  Arrays ref = random_contacts(203, p, 13);
  Arrays simd = ref;
  const Arrays before = ref;
  reference_loop(ref, 5, 203, p, 1e-6);
  simd_loop(SimdArch::Best, simd, simd.particles(), 5, 203, p, 1e-6);
  expect_same(ref, simd, 203);
  for (std::size_t k = 0; k < 5; ++k) {
    for (std::size_t f = 0; f < 10; ++f) EXPECT_EQ(simd.h[f][k], before.h[f][k]) << "history " << f << " pair " << k;
    EXPECT_EQ(simd.flags[k], before.flags[k]) << "pair " << k;
  }
}

TEST(SimdKernel, RefusesHistoryAndResultsThatAreNotBlocked) {
  // Ten separate arrays: the loop reads a batch's fields from one base, so it must refuse them.
  const ContactParams p = paper_params();
  Arrays a = random_contacts(16, p, 3);
  HistoryView h{a.h[0].data(), a.h[1].data(), a.h[2].data(), a.h[3].data(), a.h[4].data(),
                a.h[5].data(), a.h[6].data(), a.h[7].data(), a.h[8].data(), a.h[9].data()};
  PairResultView r{a.out[0].data(), a.out[1].data(), a.out[2].data(), a.out[3].data(),  a.out[4].data(), a.out[5].data(),
                   a.out[6].data(), a.out[7].data(), a.out[8].data(), a.out[9].data(), a.out[10].data(), a.flags.data()};
  EXPECT_FALSE(is_blocked(h));
  EXPECT_FALSE(is_blocked(r));
  EXPECT_THROW(contact_loop_simd(SimdArch::Best, a.particles(), a.pairs(), h, r, 0, 16, 1.0, p, 1e-6),
               std::invalid_argument);
  std::vector<double, xsimd::aligned_allocator<double, 64>> history(blocked_size(16)), results(blocked_size(16));
  EXPECT_TRUE(is_blocked(blocked_history(history.data())));
  EXPECT_THROW(contact_loop_simd(SimdArch::Best, a.particles(), a.pairs(), blocked_history(history.data()), r, 0, 16,
                                 1.0, p, 1e-6),
               std::invalid_argument);
  EXPECT_NO_THROW(contact_loop_simd(SimdArch::Best, a.particles(), a.pairs(), blocked_history(history.data()),
                                    blocked_results(results.data(), a.out[10].data(), a.flags.data()), 0, 16, 1.0, p,
                                    1e-6));
}

namespace {

std::uint64_t bits_of(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Each of the law's fused operations on a batch against the same operation on one contact,
// bit for bit, lane by lane.
template <class B>
void expect_lanes_like_one_contact(double a, double b, double c) {
  using lanes::Fused;
  const B va(a), vb(b), vc(c);
  const double one[4] = {lanes::fused<Fused::Add>(a, b, c), lanes::fused<Fused::Sub>(a, b, c),
                         lanes::fused<Fused::NegatedAdd>(a, b, c), lanes::fused<Fused::NegatedSub>(a, b, c)};
  const B batch[4] = {lanes::fused<Fused::Add>(va, vb, vc), lanes::fused<Fused::Sub>(va, vb, vc),
                      lanes::fused<Fused::NegatedAdd>(va, vb, vc), lanes::fused<Fused::NegatedSub>(va, vb, vc)};
  for (int op = 0; op < 4; ++op) {
    alignas(64) double lane[B::size];
    batch[op].store_aligned(lane);
    for (std::size_t l = 0; l < B::size; ++l)
      EXPECT_EQ(bits_of(lane[l]), bits_of(one[op])) << "operation " << op << " lane " << l << " of " << B::size;
  }
}

}  // namespace

TEST(Lanes, FusedMultiplyAddsRoundOnceWithFmaAndGiveABatchTheBitsOfOneContact) {
  // a b = 1 - 2^-60 exactly, which rounds to 1: a b - 1 is -2^-60 with one rounding and 0 with two.
  const double a = 1.0 + std::ldexp(1.0, -30), b = 1.0 - std::ldexp(1.0, -30);
#if defined(__FMA__)
  const double e = std::ldexp(1.0, -60);  // the build fuses: one rounding
#else
  const double e = 0.0;  // no FMA (the portable build): two roundings, as the expressions read
#endif
  EXPECT_EQ(lanes::fma(a, b, -1.0), -e);
  EXPECT_EQ(lanes::fms(a, b, 1.0), -e);
  EXPECT_EQ(lanes::fnma(a, b, 1.0), e);
  EXPECT_EQ(lanes::fnms(a, b, -1.0), e);
  expect_lanes_like_one_contact<xsimd::batch<double>>(a, b, -1.0);
  expect_lanes_like_one_contact<xsimd::batch<double>>(a, b, 1.0);
#if XSIMD_WITH_AVX2
  expect_lanes_like_one_contact<xsimd::batch<double, xsimd::avx2>>(a, b, -1.0);
#endif
  // The distance's norm stays unfused, as the reference computes it (for this r the fused
  // squares give another rounding of |r|).
  const lanes::Vec3<double> r{0x1.1490d211dcd8p-7, -0x1.bc3335d29e9p-7, -0x1.070d90712f6f2p-2};
  EXPECT_EQ(lanes::norm(r), std::sqrt(r.x * r.x + r.y * r.y + r.z * r.z));
#if defined(__FMA__)
  EXPECT_NE(std::sqrt(lanes::dot(r, r)), lanes::norm(r));
#endif
}

// How fast the particle update of a step can be at N = 1728, the default case: the least work a
// step must do to every particle's arrays, as bare loops over structure-of-arrays, no contacts.
//  - "kick and drift": the half kick from the forces and torques and the drift (I1), with the
//    largest speed for the pair-list test; 15 arrays read, 9 written. One inverse mass and one
//    inverse inertia serve all particles (equal radii), the least an update can read.
//  - "first half as model.md": also the growth of every radius (G3) and the background damping
//    that starts the force sums (B1, B2); 16 arrays read, 16 written.
//  - "first half, then packing": the first half followed, in chunks of 256 particles, by the
//    engine's copy of the particles into the kernel's rows (kernels::pack_particles), as a step
//    does from N/4 candidate pairs on.
//  - "first half on rows": the same arithmetic as "first half as model.md", bit for bit, on the
//    particles kept in the kernel's rows [x y z a][vx vy vz wx][wy wz 0 0] and the forces in
//    rows [fx fy fz tx][ty tz 0 0]: what a step would cost if the rows were the particles' only
//    copy (AVX-512 builds only). The program checks that it gives the arrays' loop's bits.
// The 16 arrays of 1728 doubles (221 kB) do not fit L1, so every loop streams them between L2
// and the core every step. docs/benchmarks.md ("Nineteenth session") sets these times against
// the targets. Prints the median of 41 timings of 2000 steps, the cycles per particle at the
// clock of a chain of dependent integer adds, and what 5,294,203 steps (a default run) take.
// Run: taskset -c 0 build/bench/particle_floor
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <vector>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "cycle_clock.hpp"
#include "swell/kernels/packed.hpp"

namespace {

using swell::bench::ns_per_cycle;
using swell::bench::seconds_since;

constexpr std::size_t kParticles = 1728;
constexpr int kSteps = 2000, kTimings = 41;
constexpr double kRunSteps = 5294203.0;

struct Arrays {
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, radius;
  Arrays() {
    for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius})
      a->assign(kParticles, 1e-3);
  }
};

// Values of the default case's order, kept near constant so that nothing under- or overflows.
constexpr double kHalf = 2.3e-6, kDt = 4.6e-6, kInverseMass = 1.0, kDamping = 2e-5, kGrowth = 1.0000001;

double kick_drift(Arrays& a) {
  double* __restrict x = a.x.data(); double* __restrict y = a.y.data(); double* __restrict z = a.z.data();
  double* __restrict vx = a.vx.data(); double* __restrict vy = a.vy.data(); double* __restrict vz = a.vz.data();
  double* __restrict wx = a.wx.data(); double* __restrict wy = a.wy.data(); double* __restrict wz = a.wz.data();
  const double* __restrict fx = a.fx.data(); const double* __restrict fy = a.fy.data();
  const double* __restrict fz = a.fz.data(); const double* __restrict tx = a.tx.data();
  const double* __restrict ty = a.ty.data(); const double* __restrict tz = a.tz.data();
  const double c = kInverseMass * kHalf;
  double largest = 0.0;
#pragma omp simd reduction(max : largest)
  for (std::size_t i = 0; i < kParticles; ++i) {
    const double ux = vx[i] + fx[i] * c, uy = vy[i] + fy[i] * c, uz = vz[i] + fz[i] * c;
    const double ox = wx[i] + tx[i] * c, oy = wy[i] + ty[i] * c, oz = wz[i] + tz[i] * c;
    vx[i] = ux, vy[i] = uy, vz[i] = uz, wx[i] = ox, wy[i] = oy, wz[i] = oz;
    x[i] += ux * kDt, y[i] += uy * kDt, z[i] += uz * kDt;
    largest = std::max(largest, ux * ux + uy * uy + uz * uz);
  }
  return largest;
}

double first_half(Arrays& a, std::size_t begin = 0, std::size_t end = kParticles) {
  double* __restrict x = a.x.data(); double* __restrict y = a.y.data(); double* __restrict z = a.z.data();
  double* __restrict vx = a.vx.data(); double* __restrict vy = a.vy.data(); double* __restrict vz = a.vz.data();
  double* __restrict wx = a.wx.data(); double* __restrict wy = a.wy.data(); double* __restrict wz = a.wz.data();
  double* __restrict fx = a.fx.data(); double* __restrict fy = a.fy.data(); double* __restrict fz = a.fz.data();
  double* __restrict tx = a.tx.data(); double* __restrict ty = a.ty.data(); double* __restrict tz = a.tz.data();
  double* __restrict r = a.radius.data();
  const double c = kInverseMass * kHalf;
  double largest = 0.0;
#pragma omp simd reduction(max : largest)
  for (std::size_t i = begin; i < end; ++i) {
    const double ux = vx[i] + fx[i] * c, uy = vy[i] + fy[i] * c, uz = vz[i] + fz[i] * c;
    const double ox = wx[i] + tx[i] * c, oy = wy[i] + ty[i] * c, oz = wz[i] + tz[i] * c;
    vx[i] = ux, vy[i] = uy, vz[i] = uz, wx[i] = ox, wy[i] = oy, wz[i] = oz;
    x[i] += ux * kDt, y[i] += uy * kDt, z[i] += uz * kDt;
    const double grown = r[i] * kGrowth;  // G3
    r[i] = grown;
    fx[i] = -kDamping * ux, fy[i] = -kDamping * uy, fz[i] = -kDamping * uz;  // B1
    const double q = -kDamping * grown * grown;                              // B2
    tx[i] = q * ox, ty[i] = q * oy, tz[i] = q * oz;
    largest = std::max(largest, ux * ux + uy * uy + uz * uz);
  }
  return largest;
}

// The engine's order of work from N/4 pairs on: each chunk packed right after its first half,
// while the chunk is still in L1.
struct Packed {
  Arrays a;
  std::vector<double> rows = std::vector<double>(swell::kernels::kPackedStride * kParticles + 8);
  double* aligned() { return rows.data() + (4 - reinterpret_cast<std::uintptr_t>(rows.data()) / 8 % 4) % 4; }
};

double first_half_then_pack(Packed& p) {
  constexpr std::size_t kChunk = 256;
  Arrays& a = p.a;
  const swell::kernels::ParticleView view{a.x.data(),  a.y.data(),  a.z.data(),  a.vx.data(),    a.vy.data(),
                                          a.vz.data(), a.wx.data(), a.wy.data(), a.wz.data(), a.radius.data()};
  double largest = 0.0;
  for (std::size_t c = 0; c < kParticles; c += kChunk) {
    largest = std::max(largest, first_half(a, c, std::min(kParticles, c + kChunk)));
    swell::kernels::pack_particles(view, c, std::min(kParticles, c + kChunk), p.aligned());
  }
  return largest;
}

#if defined(__AVX512F__)
struct Rows {
  std::vector<double> storage = std::vector<double>(20 * kParticles + 4, 0.0);
  double* particles() { return aligned(); }                         // 12 doubles a particle
  double* forces() { return aligned() + 12 * kParticles; }          // 8 doubles a particle
  double* aligned() { return storage.data() + (4 - reinterpret_cast<std::uintptr_t>(storage.data()) / 8 % 4) % 4; }
  Rows() {
    double* p = particles();
    for (std::size_t i = 0; i < kParticles; ++i)
      for (int f = 0; f < 10; ++f) p[12 * i + static_cast<std::size_t>(f)] = 1e-3;
    double* q = forces();
    for (std::size_t i = 0; i < kParticles; ++i)
      for (int f = 0; f < 6; ++f) q[8 * i + static_cast<std::size_t>(f)] = 1e-3;
  }
};

double first_half_on_rows(Rows& r) {
  double* p = r.particles();
  double* q = r.forces();
  const double c = kInverseMass * kHalf;
  const __m256d kick_b = _mm256_set1_pd(c), kick_c = _mm256_setr_pd(c, c, 0.0, 0.0);
  const __m256d keep_grow = _mm256_setr_pd(1.0, 1.0, 1.0, kGrowth), drift = _mm256_setr_pd(kDt, kDt, kDt, 0.0);
  const __m256d damping = _mm256_set1_pd(-kDamping);
  __m256d largest = _mm256_setzero_pd();
  for (std::size_t i = 0; i < kParticles; ++i, p += 12, q += 8) {
    const __m256d b = _mm256_add_pd(_mm256_load_pd(p + 4), _mm256_mul_pd(_mm256_load_pd(q), kick_b));  // [v wx]
    const __m256d cc = _mm256_add_pd(_mm256_load_pd(p + 8), _mm256_mul_pd(_mm256_load_pd(q + 4), kick_c));  // [wy wz 0 0]
    // x + v dt in lanes 0-2 (x * 1 is exact), a * growth + wx * 0 = a * growth in lane 3.
    const __m256d a = _mm256_add_pd(_mm256_mul_pd(_mm256_load_pd(p), keep_grow), _mm256_mul_pd(b, drift));
    const __m256d grown = _mm256_permute4x64_pd(a, 0xFF);
    const __m256d torque = _mm256_mul_pd(_mm256_mul_pd(damping, grown), grown);  // -g a a, as B2 rounds it
    const __m256d f = _mm256_mul_pd(b, _mm256_blend_pd(damping, torque, 0x8));
    _mm256_store_pd(p, a);
    _mm256_store_pd(p + 4, b);
    _mm256_store_pd(p + 8, cc);
    _mm256_store_pd(q, f);
    _mm256_store_pd(q + 4, _mm256_mul_pd(cc, torque));
    // vx vx + vy vy + vz vz in the order of the arrays' loop.
    const __m256d sq = _mm256_mul_pd(b, b);
    const __m256d sum = _mm256_add_pd(_mm256_add_pd(sq, _mm256_permute_pd(sq, 0x1)), _mm256_permute4x64_pd(sq, 0xAA));
    largest = _mm256_max_pd(largest, sum);
  }
  return _mm256_cvtsd_f64(largest);
}

// Whether the rows' loop gives the arrays' loop's bits: 100 steps from distinct values in both.
bool rows_match_arrays() {
  Arrays a;
  Rows r;
  std::vector<double>* fields[] = {&a.x, &a.y, &a.z, &a.radius, &a.vx, &a.vy, &a.vz, &a.wx, &a.wy, &a.wz};  // row order
  std::vector<double>* forces[] = {&a.fx, &a.fy, &a.fz, &a.tx, &a.ty, &a.tz};
  double* p = r.particles();
  double* q = r.forces();
  for (std::size_t i = 0; i < kParticles; ++i) {
    for (std::size_t f = 0; f < 10; ++f)
      (*fields[f])[i] = p[12 * i + f] = f == 3 ? 5e-4 * (1.0 + 1e-5 * static_cast<double>(i))
                                               : 1e-3 * (1.0 + 0.37 * static_cast<double>(f) + 1e-4 * static_cast<double>(i)) *
                                                     ((i + f) % 3 ? 1.0 : -1.0);
    for (std::size_t f = 0; f < 6; ++f)
      (*forces[f])[i] = q[8 * i + f] = 2e-3 * (1.0 + 0.11 * static_cast<double>(f) - 2e-4 * static_cast<double>(i));
  }
  bool same = true;
  for (int k = 0; k < 100; ++k) same = same && first_half(a) == first_half_on_rows(r);
  for (std::size_t i = 0; i < kParticles; ++i) {
    for (std::size_t f = 0; f < 10; ++f) same = same && (*fields[f])[i] == p[12 * i + f];
    for (std::size_t f = 0; f < 6; ++f) same = same && (*forces[f])[i] == q[8 * i + f];
  }
  return same;
}
#endif

volatile double sink;

template <class State, class Loop>
void report(const char* name, Loop loop, double cycle_ns) {
  State a;
  std::vector<double> us;
  double s = 0.0;
  for (int t = 0; t < kTimings; ++t) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < kSteps; ++k) s += loop(a);
    us.push_back(seconds_since(t0) * 1e6 / kSteps);
  }
  sink = s;
  std::sort(us.begin(), us.end());
  const double median = us[kTimings / 2];
  std::printf("%-26s %6.3f us a step (min %.3f, max %.3f), %5.1f cycles a particle, %5.1f s for %.0f steps\n", name,
              median, us.front(), us.back(), median * 1e3 / cycle_ns / kParticles, median * 1e-6 * kRunSteps,
              kRunSteps);
}

}  // namespace

int main() {
  const double cycle_ns = ns_per_cycle();
  std::printf("clock: %.2f GHz (dependent integer adds); N = %zu, median of %d timings of %d steps\n", 1.0 / cycle_ns,
              kParticles, kTimings, kSteps);
  report<Arrays>("kick and drift", kick_drift, cycle_ns);
  report<Arrays>("first half as model.md", [](Arrays& a) { return first_half(a); }, cycle_ns);
  report<Packed>("first half, then packing", first_half_then_pack, cycle_ns);
#if defined(__AVX512F__)
  report<Rows>("first half on rows", first_half_on_rows, cycle_ns);
  std::printf("first half on rows after 100 steps: %s\n",
              rows_match_arrays() ? "the same bits as the arrays' loop" : "NOT the bits of the arrays' loop");
#endif
}

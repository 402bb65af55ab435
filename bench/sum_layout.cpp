// The ordered sum of a step (Simulation::contact_part's two passes until the thirtieth session:
// the second particles' terms in pair order, then each first particle's run, each pass over six
// result columns) into the engine's six force arrays against the
// same additions, in the same order, into one row of 8 doubles (one cache line) a particle:
// what the sum would cost if the forces were kept in rows. Each state of the command line is
// loaded and stepped once; its touching pairs in key order and their results are then summed
// 201 times each way, alternating, each time after streaming 256 kB through the caches (about
// what a step's first half streams) so that the sums start in L2, as in a step. Prints the medians, their ratio (> 1: the rows are faster)
// and whether the two layouts hold the same bits. docs/benchmarks.md, "Nineteenth session".
// Run: cd bench/peers/states && taskset -c 0 ../../../build/bench/sum_layout dilute.h5 nu02.h5 loose.h5 dense.h5 nu075.h5
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <utility>
#include <vector>

#include "bench_states.hpp"

namespace {

// As the engine's PairTerms and ForceSums: restrict tells the compiler that the sums do not
// alias the terms, which the engine's passes rely on.
struct Terms {
  const double* __restrict fx;
  const double* __restrict fy;
  const double* __restrict fz;
  const double* __restrict tx;
  const double* __restrict ty;
  const double* __restrict tz;
};
struct Arrays {
  double* __restrict fx;
  double* __restrict fy;
  double* __restrict fz;
  double* __restrict tx;
  double* __restrict ty;
  double* __restrict tz;
};
constexpr std::size_t kRow = 8;

// The engine's two passes as simulation.cpp had them (add_second_particle_sums, then
// add_first_particle_sums, on result columns) to be timed outside a step.
__attribute__((noinline)) void sum_into_arrays(const std::int32_t* __restrict pi, const std::int32_t* __restrict pj,
                                               const Terms ci, const Terms cj, const std::int32_t* __restrict list,
                                               std::size_t count, const Arrays k) {
  for (std::size_t t = 0; t < count; ++t) {
    const auto q = static_cast<std::size_t>(list[t]);
    const auto j = static_cast<std::size_t>(pj[q]);
    k.fx[j] -= cj.fx[q], k.fy[j] -= cj.fy[q], k.fz[j] -= cj.fz[q];
    k.tx[j] += cj.tx[q], k.ty[j] += cj.ty[q], k.tz[j] += cj.tz[q];
  }
  for (std::size_t t = 0; t < count;) {
    const auto i = pi[list[t]];
    double sx = 0, sy = 0, sz = 0, ux = 0, uy = 0, uz = 0;
    for (; t < count && pi[list[t]] == i; ++t) {
      const auto q = static_cast<std::size_t>(list[t]);
      sx += ci.fx[q], sy += ci.fy[q], sz += ci.fz[q];
      ux += ci.tx[q], uy += ci.ty[q], uz += ci.tz[q];
    }
    const auto u = static_cast<std::size_t>(i);
    k.fx[u] += sx, k.fy[u] += sy, k.fz[u] += sz;
    k.tx[u] += ux, k.ty[u] += uy, k.tz[u] += uz;
  }
}

// The same passes, line for line, with component c of particle i at rows[8 i + c].
__attribute__((noinline)) void sum_into_rows(const std::int32_t* __restrict pi, const std::int32_t* __restrict pj,
                                             const Terms ci, const Terms cj, const std::int32_t* __restrict list,
                                             std::size_t count, double* __restrict rows) {
  for (std::size_t t = 0; t < count; ++t) {
    const auto q = static_cast<std::size_t>(list[t]);
    double* k = rows + kRow * static_cast<std::size_t>(pj[q]);
    k[0] -= cj.fx[q], k[1] -= cj.fy[q], k[2] -= cj.fz[q];
    k[3] += cj.tx[q], k[4] += cj.ty[q], k[5] += cj.tz[q];
  }
  for (std::size_t t = 0; t < count;) {
    const auto i = pi[list[t]];
    double sx = 0, sy = 0, sz = 0, ux = 0, uy = 0, uz = 0;
    for (; t < count && pi[list[t]] == i; ++t) {
      const auto q = static_cast<std::size_t>(list[t]);
      sx += ci.fx[q], sy += ci.fy[q], sz += ci.fz[q];
      ux += ci.tx[q], uy += ci.ty[q], uz += ci.tz[q];
    }
    double* k = rows + kRow * static_cast<std::size_t>(i);
    k[0] += sx, k[1] += sy, k[2] += sz;
    k[3] += ux, k[4] += uy, k[5] += uz;
  }
}

volatile double sink;

// Medians of 201 timings of each sum, the two alternating (which goes first changes each time),
// each after streaming 256 kB through the caches.
template <class A, class B>
std::pair<double, double> medians_us(A sum_a, B sum_b) {
  std::vector<double> evict(std::size_t{1} << 15, 1.0), us_a, us_b;
  double s = 0.0;
  auto timed = [&](auto sum, std::vector<double>& us) {
    for (std::size_t e = 0; e < evict.size(); e += 8) s += evict[e];
    const auto t0 = std::chrono::steady_clock::now();
    sum();
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  };
  for (int r = 0; r < 201; ++r) {
    if (r % 2) {
      timed(sum_a, us_a), timed(sum_b, us_b);
    } else {
      timed(sum_b, us_b), timed(sum_a, us_a);
    }
  }
  sink = s;
  std::sort(us_a.begin(), us_a.end());
  std::sort(us_b.begin(), us_b.end());
  return {us_a[us_a.size() / 2], us_b[us_b.size() / 2]};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: sum_layout STATE.h5...\n");
    return 2;
  }
  for (int a = 1; a < argc; ++a) {
    auto sim = swell::bench::from_state(argv[a], swell::KernelKind::Simd);
    sim->step();
    const std::vector<std::int32_t> list = sim->touching_rows_in_key_order();
    const swell::PairResults& r = sim->pair_results();
    const std::int32_t* pi = sim->pairs().first().data();
    const std::int32_t* pj = sim->pairs().second().data();
    // The results as columns, one array per field, as the engine kept them before blocking them.
    std::vector<double> column[9];
    for (std::size_t f = 0; f < 9; ++f) column[f] = r.column(f);
    const Terms ci{column[0].data(), column[1].data(), column[2].data(),
                   column[3].data(), column[4].data(), column[5].data()};
    const Terms cj{column[0].data(), column[1].data(), column[2].data(),
                   column[6].data(), column[7].data(), column[8].data()};
    const std::size_t n = sim->particles().size();
    std::vector<double> arrays(6 * n, 0.0), storage(kRow * n + kRow, 0.0);
    double* rows = storage.data() + (kRow - reinterpret_cast<std::uintptr_t>(storage.data()) / 8 % kRow) % kRow;
    const Arrays k{arrays.data(), arrays.data() + n, arrays.data() + 2 * n, arrays.data() + 3 * n,
                   arrays.data() + 4 * n, arrays.data() + 5 * n};
    const auto [in_arrays, in_rows] =
        medians_us([&] { sum_into_arrays(pi, pj, ci, cj, list.data(), list.size(), k); },
                   [&] { sum_into_rows(pi, pj, ci, cj, list.data(), list.size(), rows); });
    // Both took the same 201 sums from zero, so equal layouts of the same additions hold equal bits.
    std::size_t differ = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double* row = rows + kRow * i;
      for (std::size_t c = 0; c < 6; ++c)
        if (row[c] != arrays[c * n + i]) {
          ++differ;
          break;
        }
    }
    std::printf("%s: %zu contacts, six arrays %.2f us, rows %.2f us, ratio %.3f, particles whose sums differ: %zu\n",
                argv[a], list.size(), in_arrays, in_rows, in_arrays / in_rows, differ);
  }
}

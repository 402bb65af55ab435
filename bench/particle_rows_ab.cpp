// Steps of each state with the particles kept in rows (Simulation::set_particle_rows, the
// default) and in the arrays, alternating in one process so that both see the machine in the
// same states: 120 rounds of advance(128) each way, the order swapped every round. Prints the
// median time a step of each and their ratio (> 1: the rows are faster), with the number of steps
// the rows applied to. docs/benchmarks.md, "Nineteenth session".
// Run: cd bench/peers/states && taskset -c 0 ../../../build/bench/particle_rows_ab dilute.h5 nu02.h5 loose.h5 dense.h5 nu075.h5
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "bench_states.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: particle_rows_ab STATE.h5...\n");
    return 2;
  }
  constexpr int kRounds = 120, kSteps = 128;
  for (int a = 1; a < argc; ++a) {
    const auto state = swell::bench::from_state(argv[a], swell::KernelKind::Simd);
    swell::Simulation rows = *state, arrays = *state;
    arrays.set_particle_rows(false);
    std::vector<double> us_rows, us_arrays;
    for (int r = 0; r < kRounds; ++r)
      for (int k = 0; k < 2; ++k) {
        const bool in_rows = (r + k) % 2 == 0;
        const auto t0 = std::chrono::steady_clock::now();
        (in_rows ? rows : arrays).advance(kSteps);
        const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
        (in_rows ? us_rows : us_arrays).push_back(us / kSteps);
      }
    std::sort(us_rows.begin(), us_rows.end());
    std::sort(us_arrays.begin(), us_arrays.end());
    const double m_rows = us_rows[us_rows.size() / 2], m_arrays = us_arrays[us_arrays.size() / 2];
    std::printf("%s: rows %.2f us, arrays %.2f us a step, arrays / rows %.3f (rows in %lld of %lld steps)\n", argv[a],
                m_rows, m_arrays, m_arrays / m_rows, static_cast<long long>(rows.row_steps()),
                static_cast<long long>(rows.step_count() - state->step_count()));
  }
}

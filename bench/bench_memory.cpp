// Peak memory per particle: builds the packing of a state file tiled copies^3 times, takes
// 20 steps and one more rebuild of the lists, and prints the process's peak resident set divided by N, the wall time per
// particle-step of those steps (one thread), and the pressure (a finite figure is the check that
// the steps ran without trouble).
// Run: build/bench/bench_memory bench/peers/states/dense.h5 4
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench_states.hpp"

using namespace swell;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: bench_memory STATE.h5 COPIES\n");
    return 2;
  }
  std::size_t n = 0;
  double contacts = 0, pressure = 0, seconds = 0;
  constexpr int kSteps = 20;
  {
    const auto small = bench::from_state(argv[1], KernelKind::Simd);
    const auto big = bench::tiled(*small, std::atoi(argv[2]));
    big->set_threads(1);
    const auto start = std::chrono::steady_clock::now();
    for (int s = 0; s < kSteps; ++s) big->step();
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // A second rebuild from cells: the pair list's merges then have both their tables at full
    // size, as in a long run (the first rebuild leaves the spare one empty).
    big->refresh();
    n = big->particles().size();
    const Sample sample = big->sample();
    contacts = static_cast<double>(sample.contacts);
    pressure = sample.pressure;
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double bytes = static_cast<double>(usage.ru_maxrss) * 1024.0;
  std::printf("N %zu contacts %.0f peak_rss_MiB %.1f bytes_per_particle %.0f ns_per_particle_step %.0f p %.6g\n", n,
              contacts, bytes / 1048576.0, bytes / static_cast<double>(n),
              seconds * 1e9 / (kSteps * static_cast<double>(n)), pressure);
  return std::isfinite(pressure) ? 0 : 1;
}

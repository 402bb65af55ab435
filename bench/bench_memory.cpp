// Peak memory per particle: builds the packing of a state file tiled copies^3 times, takes
// 20 steps, and prints the process's peak resident set divided by N.
// Run: build/bench/bench_memory bench/peers/states/dense.h5 4
#include <sys/resource.h>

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
  double contacts = 0;
  {
    const auto small = bench::from_state(argv[1], KernelKind::Simd);
    const auto big = bench::tiled(*small, std::atoi(argv[2]));
    for (int s = 0; s < 20; ++s) big->step();
    n = big->particles().size();
    contacts = static_cast<double>(big->sample().contacts);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double bytes = static_cast<double>(usage.ru_maxrss) * 1024.0;
  std::printf("N %zu contacts %.0f peak_rss_MiB %.1f bytes_per_particle %.0f\n", n, contacts, bytes / 1048576.0,
              bytes / static_cast<double>(n));
  return 0;
}

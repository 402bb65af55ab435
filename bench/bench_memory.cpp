// Peak memory per particle: builds the nu = 0.64 packing of a state file tiled copies^3 times,
// takes 20 steps, and prints the process's peak resident set divided by N.
// Run: build/bench/bench_memory bench/peers/states/dense.h5 4
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "swell/engine/config.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/engine/state_file.hpp"

using namespace swell;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: bench_memory STATE.h5 COPIES\n");
    return 2;
  }
  const std::string path = argv[1];
  const int copies = std::atoi(argv[2]);
  std::string config_text;
  {
    h5::Handle file = h5::open_file(path);
    config_text = h5::read_attribute_string(file.get(), "config");
  }
  Config small_config = parse_config(config_text, {"growth.target_volume_fraction=0.75"});
  std::size_t n = 0;
  double contacts = 0;
  {
    Simulation small(small_config);
    load_final_state(small, path, Phase::Growth);
    Config c = small_config;
    c.system.n_per_side *= copies;
    c.system.box_length *= copies;
    Simulation big(c);
    const Particles& a = small.particles();
    Particles& b = big.mutable_particles();
    const double L = small_config.system.box_length;
    std::size_t k = 0;
    for (int tz = 0; tz < copies; ++tz)
      for (int ty = 0; ty < copies; ++ty)
        for (int tx = 0; tx < copies; ++tx)
          for (std::size_t q = 0; q < a.size(); ++q, ++k) {
            b.id[k] = static_cast<std::int32_t>(k);
            b.x[k] = a.x[q] - L * std::floor(a.x[q] / L) + tx * L;
            b.y[k] = a.y[q] - L * std::floor(a.y[q] / L) + ty * L;
            b.z[k] = a.z[q] - L * std::floor(a.z[q] / L) + tz * L;
            b.vx[k] = a.vx[q], b.vy[k] = a.vy[q], b.vz[k] = a.vz[q];
            b.set_radius(k, a.radius[q], c.system.density);
          }
    big.replace_history({}, ContactTable{});
    big.adopt_state(small.time(), Phase::Growth);
    for (int s = 0; s < 20; ++s) big.step();
    n = big.particles().size();
    contacts = static_cast<double>(big.sample().contacts);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double bytes = static_cast<double>(usage.ru_maxrss) * 1024.0;
  std::printf("N %zu contacts %.0f peak_rss_MiB %.1f bytes_per_particle %.0f\n", n, contacts, bytes / 1048576.0,
              bytes / static_cast<double>(n));
  return 0;
}

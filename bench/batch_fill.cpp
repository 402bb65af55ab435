// How full the contact kernel's 8-lane batches are: for each state file, 200 steps from its
// /final group, then the number of batches of 8 consecutive candidate pairs (in the pair list's
// storage order, contacts of the last filter first: PairList::arrange) with t = 0..8 pairs in
// contact, the batches the law runs on (in place when t >= 4, the rest deferred and packed into
// full batches: contact_loop_simd.cpp) and the batches a list with all contacts side by side
// would need. The gap is what the contacts formed or broken since the last filter cost.
//   build/bench/batch_fill bench/peers/states/dilute.h5 bench/peers/states/dense.h5
#include <cstdio>

#include "bench_states.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s STATE.h5 ...\n", argv[0]);
    return 2;
  }
  for (int a = 1; a < argc; ++a) {
    try {
      auto sim = swell::bench::from_state(argv[a], swell::KernelKind::Simd);
      for (int s = 0; s < 200; ++s) sim->step();
      const auto& flags = sim->pair_results().flags;
      long count[9] = {0}, touching = 0;
      for (std::size_t q = 0; q + 8 <= flags.size(); q += 8) {
        int t = 0;
        for (std::size_t l = 0; l < 8; ++l) t += flags[q + l] & swell::kernels::kTouching;
        ++count[t];
        touching += t;
      }
      long in_place = 0, deferred = 0;  // batches run where they are; pairs moved to full batches
      for (int t = 1; t <= 8; ++t) {
        if (t >= 4)
          in_place += count[t];
        else
          deferred += t * count[t];
      }
      std::printf("%s: %zu candidate pairs, %ld in contact (whole batches only)\n  batches with t contacts:",
                  argv[a], flags.size(), touching);
      for (int t = 0; t <= 8; ++t) std::printf(" %d:%ld", t, count[t]);
      std::printf("\n  law batches: %ld in place + %ld deferred = %ld; contacts side by side: %ld\n", in_place,
                  (deferred + 7) / 8, in_place + (deferred + 7) / 8, (touching + 7) / 8);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[a], e.what());
      return 1;
    }
  }
  return 0;
}

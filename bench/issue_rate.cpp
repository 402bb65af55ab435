// How many instructions per cycle this core takes in when nothing waits: runs of independent
// NOPs, 512-bit register moves, adds, multiplies, shuffles and mixes of them, each run repeated
// in a short loop (the micro-op cache holds it). Against these rates, bench/probe_kernel.sh
// measures what the same instructions cost inside the contact kernel: when an added NOP costs
// far more there than here, the kernel is not short of any unit but of room in the
// out-of-order window.
// Run: taskset -c 0 build/bench/issue_rate
#include <chrono>
#include <cstdint>
#include <cstdio>

#include "cycle_clock.hpp"

#if defined(__AVX512F__)
namespace {

using swell::bench::ns_per_cycle;
using swell::bench::seconds_since;

// Each body is 4 instructions, repeated 250 times per loop iteration (about 6 kB of code at most).
#define SWELL_RATE(name, body)                                                                                     \
  do {                                                                                                             \
    const std::int64_t n = 400000;                                                                                 \
    const auto t0 = std::chrono::steady_clock::now();                                                              \
    for (std::int64_t i = 0; i < n; ++i)                                                                           \
      __asm__ volatile(".rept 250\n" body "\n.endr" ::: "xmm0", "xmm1", "xmm2", "xmm3", "r8", "r9");             \
    const double cycles = seconds_since(t0) * 1e9 / cycle_ns;                                                      \
    std::printf("%-46s %5.2f per cycle\n", name, 1000.0 * static_cast<double>(n) / cycles);                        \
  } while (0)

}  // namespace

int main() {
  const double cycle_ns = ns_per_cycle();
  std::printf("clock: %.2f GHz (dependent integer adds)\n", 1.0 / cycle_ns);
  SWELL_RATE("nop (1 byte)", "nop\n nop\n nop\n nop");
  SWELL_RATE("nop (8 bytes)", ".byte 0x0f,0x1f,0x84,0,0,0,0,0\n .byte 0x0f,0x1f,0x84,0,0,0,0,0\n"
                              ".byte 0x0f,0x1f,0x84,0,0,0,0,0\n .byte 0x0f,0x1f,0x84,0,0,0,0,0");
  SWELL_RATE("vmovapd zmm, zmm", "vmovapd %%zmm7, %%zmm0\n vmovapd %%zmm6, %%zmm1\n vmovapd %%zmm5, %%zmm2\n vmovapd %%zmm4, %%zmm3");
  SWELL_RATE("vaddpd zmm", "vaddpd %%zmm7, %%zmm7, %%zmm0\n vaddpd %%zmm7, %%zmm7, %%zmm1\n"
                           "vaddpd %%zmm7, %%zmm7, %%zmm2\n vaddpd %%zmm7, %%zmm7, %%zmm3");
  SWELL_RATE("vmulpd zmm", "vmulpd %%zmm7, %%zmm7, %%zmm0\n vmulpd %%zmm7, %%zmm7, %%zmm1\n"
                           "vmulpd %%zmm7, %%zmm7, %%zmm2\n vmulpd %%zmm7, %%zmm7, %%zmm3");
  SWELL_RATE("vaddpd, vmulpd zmm alternating", "vaddpd %%zmm7, %%zmm7, %%zmm0\n vmulpd %%zmm7, %%zmm7, %%zmm1\n"
                                               "vaddpd %%zmm7, %%zmm7, %%zmm2\n vmulpd %%zmm7, %%zmm7, %%zmm3");
  SWELL_RATE("vunpcklpd zmm", "vunpcklpd %%zmm7, %%zmm6, %%zmm0\n vunpcklpd %%zmm7, %%zmm6, %%zmm1\n"
                              "vunpcklpd %%zmm7, %%zmm6, %%zmm2\n vunpcklpd %%zmm7, %%zmm6, %%zmm3");
  SWELL_RATE("vaddpd, vmulpd, vunpcklpd, vandpd zmm", "vaddpd %%zmm7, %%zmm7, %%zmm0\n vmulpd %%zmm7, %%zmm7, %%zmm1\n"
                                                      "vunpcklpd %%zmm7, %%zmm6, %%zmm2\n vandpd %%zmm7, %%zmm6, %%zmm3");
  SWELL_RATE("vaddpd, vmulpd zmm, two integer adds", "vaddpd %%zmm7, %%zmm7, %%zmm0\n vmulpd %%zmm7, %%zmm7, %%zmm1\n"
                                                     "add $1, %%r8\n add $1, %%r9");
}
#else
int main() {
  std::puts("issue_rate: built without AVX-512 (SWELL_NATIVE=OFF or no AVX-512 on the build machine)");
}
#endif

#pragma once
// The core's clock for benchmarks that report cycles: the VM shows no frequency and no hardware
// counters, but a chain of dependent integer adds retires one add per cycle.
#include <chrono>
#include <cstdint>

namespace swell::bench {

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ns per cycle, from 1e9 dependent adds (about 0.3 s).
inline double ns_per_cycle() {
  const std::int64_t n = 1000000;
  std::uint64_t x = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t i = 0; i < n; ++i) __asm__ volatile(".rept 1000\n add $1, %0\n .endr" : "+r"(x));
  return seconds_since(t0) * 1e9 / (1000.0 * static_cast<double>(n));
}

}  // namespace swell::bench

#include "swell/engine/random.hpp"

#include <cmath>

namespace swell {
namespace {
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
}  // namespace

std::uint64_t random_bits(std::uint64_t seed, std::uint64_t id, RandomPurpose purpose, std::uint64_t counter) {
  return mix(mix(mix(mix(seed) ^ id) ^ static_cast<std::uint64_t>(purpose)) ^ counter);
}

double random_uniform(std::uint64_t seed, std::uint64_t id, RandomPurpose purpose, std::uint64_t counter) {
  return (static_cast<double>(random_bits(seed, id, purpose, counter) >> 11) + 0.5) * 0x1.0p-53;
}

double random_normal(std::uint64_t seed, std::uint64_t id, RandomPurpose purpose, std::uint64_t counter) {
  const double u1 = random_uniform(seed, id, purpose, 2 * counter);
  const double u2 = random_uniform(seed, id, purpose, 2 * counter + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586476925 * u2);
}

}  // namespace swell

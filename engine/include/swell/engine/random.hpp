#pragma once
// Counter-based random numbers keyed by (seed, particle id, purpose, counter), so that a
// particle's draw does not depend on thread count or particle order (HOOMD's convention).
#include <cstdint>

namespace swell {

enum class RandomPurpose : std::uint64_t { InitialVelocity = 1 };

// 64 well-mixed bits for the key (a chain of splitmix64 finalizers).
std::uint64_t random_bits(std::uint64_t seed, std::uint64_t id, RandomPurpose purpose, std::uint64_t counter);
// Uniform on (0, 1), never 0.
double random_uniform(std::uint64_t seed, std::uint64_t id, RandomPurpose purpose, std::uint64_t counter);
// Standard normal (Box-Muller on counters 2c and 2c+1).
double random_normal(std::uint64_t seed, std::uint64_t id, RandomPurpose purpose, std::uint64_t counter);

}  // namespace swell

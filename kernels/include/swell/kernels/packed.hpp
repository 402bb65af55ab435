#pragma once
// A packed copy of what the contact loop reads of each particle, kPackedStride doubles per
// particle: [x y z a][vx vy vz wx][wy wz 0 0]. A batch of pairs then loads its particles with
// one aligned 256-bit load per group and transposes them in registers, instead of one hardware
// gather per field: on the development machine (AMD Zen 5) 20 gathers cost about twice as much
// as the loads and transposes (docs/benchmarks.md). Values are copied, not computed, so
// results are bitwise those of the plain arrays. The kernel loads lanes 10 and 11 of a row but
// never uses them: the engine keeps the inverse mass and inertia there while the rows are its
// particles' newest copy (Simulation::set_particle_rows).
#include <cstddef>

#include "swell/kernels/arrays.hpp"

namespace swell::kernels {

constexpr std::size_t kPackedStride = 12;

// Writes particles [0, n) of `p` into `packed` (kPackedStride * n doubles, 32-byte aligned).
void pack_particles(const ParticleView& p, std::size_t n, double* packed);
// Particles [begin, end) only, into their rows of the same buffer (a row is 96 bytes, so every
// row keeps the buffer's 32-byte alignment), for threads that each pack their own range.
void pack_particles(const ParticleView& p, std::size_t begin, std::size_t end, double* packed);

}  // namespace swell::kernels

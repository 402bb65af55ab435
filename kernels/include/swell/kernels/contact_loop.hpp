#pragma once
// The template law applied to pairs [begin, end) of array data: full batches with
// xsimd::batch<double, Arch>, the remainder staged into one batch of the same template, a last
// single pair at T = double.
#include <cstddef>

#include "swell/kernels/arrays.hpp"
#include "swell/kernels/params.hpp"

namespace swell::kernels {

enum class SimdArch { Best, Avx2, Avx512 };

// Lane width of the batch loop for an architecture (1 when it is not compiled in).
std::size_t simd_width(SimdArch arch);
bool simd_available(SimdArch arch);
const char* simd_name(SimdArch arch);

// Same signature and results (to round-off) as reference::contact_loop. The history and
// results must be views made by blocked_history and blocked_results (else
// std::invalid_argument): the loop reads a batch's fields from one base.
void contact_loop_simd(SimdArch arch, const ParticleView& particles, const PairView& pairs,
                       const HistoryView& history, const PairResultView& results, std::size_t begin,
                       std::size_t end, double box_length, const ContactParams& params, double dt);

}  // namespace swell::kernels

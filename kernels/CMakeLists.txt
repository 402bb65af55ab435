add_library(swell_kernels
  reference/contact_reference.cpp
  src/contact_loop_simd.cpp
  src/pack_particles.cpp
  src/touching_list.cpp
)
add_library(swell::kernels ALIAS swell_kernels)
target_include_directories(swell_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swell_kernels PUBLIC Eigen3::Eigen xsimd swell_arch PRIVATE swell_warnings)
# GCC 12's AVX-512 intrinsic headers trip -Wuninitialized on _mm512_undefined_pd (a false positive).
set_source_files_properties(src/contact_loop_simd.cpp src/pack_particles.cpp src/touching_list.cpp PROPERTIES COMPILE_OPTIONS "-Wno-uninitialized;-Wno-maybe-uninitialized")
# GCC does not schedule instructions before register allocation on x86 by default, so the law's
# batch runs in source order, one dependency chain after another. Scheduling it (with the
# register-pressure model, against spills) lets independent chains interleave: single steps
# 1.01-1.06x faster (bench/ab_steps.sh, docs/benchmarks.md). It reorders independent
# instructions only, so no result changes.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_property(SOURCE src/contact_loop_simd.cpp APPEND PROPERTY COMPILE_OPTIONS -fschedule-insns -fsched-pressure)
endif()

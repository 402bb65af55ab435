cmake_minimum_required(VERSION 3.18)
project(swell VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SWELL_NATIVE "Target the build machine's instruction set (-march=native)" ON)
option(SWELL_BUILD_TESTS "Build the GoogleTest programs" ON)
option(SWELL_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SWELL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SWELL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; implies the sanitizers)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(xsimd REQUIRED)
# Debian's xsimd 8 target names xtl as a link dependency although it is header-only and we do not
# use its xtl complex support; drop it rather than pull in another package.
set_target_properties(xsimd PROPERTIES INTERFACE_LINK_LIBRARIES "")
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(swell_warnings INTERFACE)
target_compile_options(swell_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
# Keep IEEE semantics: the SIMD kernels must agree with the reference to round-off, and the
# same input must give the same bits on every run. No -ffast-math; no FMA contraction by the
# compiler, so that the template law compiled for double and for a batch evaluates the same
# expressions: the law's fused multiply-adds are written out (kernels/.../lanes.hpp).
add_library(swell_arch INTERFACE)
target_compile_options(swell_arch INTERFACE -ffp-contract=off)
if(SWELL_NATIVE)
  target_compile_options(swell_arch INTERFACE -march=native)
else()
  target_compile_options(swell_arch INTERFACE -march=x86-64-v2)
endif()
# Sanitizers (docs/robustness.md). -fno-sanitize-recover makes a UBSan finding abort like an
# ASan one, so a finding fails the test that triggered it instead of printing and going on.
set(SWELL_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
if(SWELL_FUZZ)
  # libFuzzer is clang's; g++ has no -fsanitize=fuzzer. Say so before anything is compiled.
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SWELL_FUZZ=ON needs clang (libFuzzer), but the C++ compiler is "
      "${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}). Use a fresh build directory: "
      "cmake -S . -B build-fuzz -DSWELL_FUZZ=ON -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "
      "(Debian packages: bash tools/setup.sh --fuzz)")
  endif()
  # Every library is instrumented for coverage; only the fuzz targets link libFuzzer's main.
  target_compile_options(swell_arch INTERFACE ${SWELL_SANITIZER_FLAGS} -fsanitize=fuzzer-no-link)
  target_link_options(swell_arch INTERFACE -fsanitize=address,undefined -fsanitize=fuzzer-no-link)
elseif(SWELL_SANITIZE)
  target_compile_options(swell_arch INTERFACE ${SWELL_SANITIZER_FLAGS})
  target_link_options(swell_arch INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(tools)

if(SWELL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SWELL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

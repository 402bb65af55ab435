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
# same input must give the same bits on every run. No -ffast-math; no FMA contraction, so
# that the template law compiled for double and for a batch evaluates the same expressions.
add_library(swell_arch INTERFACE)
target_compile_options(swell_arch INTERFACE -ffp-contract=off)
if(SWELL_NATIVE)
  target_compile_options(swell_arch INTERFACE -march=native)
else()
  target_compile_options(swell_arch INTERFACE -march=x86-64-v2)
endif()
if(SWELL_SANITIZE)
  target_compile_options(swell_arch INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(swell_arch INTERFACE -fsanitize=address,undefined)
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

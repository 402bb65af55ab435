add_library(swell_kernels
  reference/contact_reference.cpp
)
add_library(swell::kernels ALIAS swell_kernels)
target_include_directories(swell_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swell_kernels PUBLIC Eigen3::Eigen xsimd swell_arch PRIVATE swell_warnings)

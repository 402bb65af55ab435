add_executable(swell swell/main.cpp swell/run_command.cpp swell/resume_command.cpp swell/session.cpp swell/info_command.cpp swell/sweep_command.cpp)
target_link_libraries(swell PRIVATE swell::engine CLI11::CLI11 OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus swell_warnings)
install(TARGETS swell RUNTIME DESTINATION bin)

# swell-fit: the two-exponential fit of e(p) (model.md section 7).
add_library(swell_fit fit/fit.cpp)
target_include_directories(swell_fit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fit)
target_link_libraries(swell_fit PUBLIC swell::engine Eigen3::Eigen PRIVATE swell_warnings)
# GCC 12 false positive in its AVX-512 intrinsic headers, reached through Eigen.
set_source_files_properties(fit/fit.cpp PROPERTIES COMPILE_OPTIONS "-Wno-uninitialized;-Wno-maybe-uninitialized")
add_executable(swell-fit fit/main.cpp)
target_link_libraries(swell-fit PRIVATE swell_fit CLI11::CLI11 swell_warnings)
install(TARGETS swell-fit RUNTIME DESTINATION bin)

add_library(swell_engine
  src/cell_list.cpp
  src/config.cpp
  src/contact_table.cpp
  src/pair_list.cpp
  src/particles.cpp
  src/hdf5_file.cpp
  src/random.cpp
  src/run_output.cpp
  src/runner.cpp
  src/simulation.cpp
  src/simulation_state.cpp
  src/checkpoint.cpp
  src/state_file.cpp
  src/stability.cpp
  src/memory_estimate.cpp
)
add_library(swell::engine ALIAS swell_engine)
target_include_directories(swell_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swell_engine PUBLIC swell::kernels fmt::fmt OpenMP::OpenMP_CXX PRIVATE tomlplusplus::tomlplusplus swell_warnings)
target_include_directories(swell_engine PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(swell_engine PUBLIC ${HDF5_C_LIBRARIES})

find_package(GTest REQUIRED)
include(GoogleTest)

# swell_test(NAME LABEL [THREADED] SOURCES...): one GoogleTest program, its tests registered with
# a label. THREADED: tests that run several OpenMP threads per step of a small system, so that a
# step is mostly synchronisation; each runs with no other test beside it (RUN_SERIAL) and with
# sleeping rather than spinning waits (OMP_WAIT_POLICY=PASSIVE), so that a waiting thread never
# holds the core its partner needs. Neither changes a result, only the time.
function(swell_test name label)
  cmake_parse_arguments(arg "THREADED" "" "" ${ARGN})
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE swell::engine swell::kernels GTest::gmock GTest::gtest GTest::gtest_main
    swell_warnings)
  target_compile_definitions(${name} PRIVATE
    SWELL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    SWELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(TARGET swell)
    target_compile_definitions(${name} PRIVATE SWELL_BINARY="$<TARGET_FILE:swell>")
  endif()
  if(arg_THREADED)
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} TIMEOUT 1800 RUN_SERIAL TRUE
      ENVIRONMENT OMP_WAIT_POLICY=PASSIVE DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} TIMEOUT 1800 DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

swell_test(test_contact_law physics test_contact_law.cpp)
swell_test(test_reference_traces physics test_reference_traces.cpp)
swell_test(test_neighbors unit test_neighbors.cpp)
swell_test(test_contacts_first unit test_contacts_first.cpp)
swell_test(test_particle_rows unit test_particle_rows.cpp)
# The rows' loops are internal to the engine; their forms are compared directly.
target_include_directories(test_particle_rows PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
swell_test(test_dynamics physics test_dynamics.cpp)
swell_test(test_config unit test_config.cpp)
swell_test(test_memory_estimate unit test_memory_estimate.cpp)
swell_test(test_output unit test_output.cpp)
swell_test(test_cli unit test_cli.cpp)
swell_test(test_long_run long test_long_run.cpp)
swell_test(test_simd_kernels physics test_simd_kernels.cpp)
swell_test(test_threads physics THREADED test_threads.cpp)
swell_test(test_split_chooser unit test_split_chooser.cpp)
swell_test(test_fit unit test_fit.cpp)
target_link_libraries(test_fit PRIVATE swell_fit)
swell_test(test_sweep unit test_sweep.cpp)
# The rule for the number of cases at once is a header of the command line tool.
target_include_directories(test_sweep PRIVATE ${PROJECT_SOURCE_DIR}/tools/swell)
add_subdirectory(fuzz)
swell_test(test_fuzz_regressions unit test_fuzz_regressions.cpp)
target_link_libraries(test_fuzz_regressions PRIVATE swell_fuzz_config_input swell_fuzz_checkpoint_input)
add_test(NAME PlotSweep.WritesNonEmptyFigures
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot_sweep_test.sh $<TARGET_FILE:swell> $<TARGET_FILE:swell-fit>
          ${PROJECT_SOURCE_DIR}/tools/plot_sweep.py)
set_tests_properties(PlotSweep.WritesNonEmptyFigures PROPERTIES LABELS unit TIMEOUT 300)
add_test(NAME Reproduce.TinyStudyEndToEnd COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(Reproduce.TinyStudyEndToEnd PROPERTIES LABELS unit TIMEOUT 600)
swell_test(test_checkpoint unit test_checkpoint.cpp)
swell_test(test_resume_cli unit test_resume_cli.cpp)
add_test(NAME Reproduce.FullStudy COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_full_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(Reproduce.FullStudy PROPERTIES LABELS long TIMEOUT 7200)

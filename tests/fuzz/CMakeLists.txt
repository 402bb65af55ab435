# Fuzzing (docs/robustness.md, "Fuzzing"). Each input format has an entry point, a library
# shared by its libFuzzer target (SWELL_FUZZ=ON, clang) and by the g++ regression test
# test_fuzz_regressions, which replays tests/fuzz/regressions/<kind>/ in every normal build.

add_library(swell_fuzz_config_input STATIC config_input.cpp)
target_link_libraries(swell_fuzz_config_input PUBLIC swell::engine PRIVATE swell_warnings)
target_include_directories(swell_fuzz_config_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
add_library(swell_fuzz_checkpoint_input STATIC checkpoint_input.cpp)
target_link_libraries(swell_fuzz_checkpoint_input PUBLIC swell::engine PRIVATE swell_warnings)
target_include_directories(swell_fuzz_checkpoint_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set(SWELL_FUZZ_RUNS 200000 CACHE STRING "inputs per fuzz target in the long ctest Fuzz.<kind>")
set(SWELL_FUZZ_SECONDS 600 CACHE STRING "time cap (s) per fuzz target in the long ctest")
set(SWELL_FUZZ_CI_RUNS 5000 CACHE STRING "inputs per fuzz target in the short ctest Fuzz.<kind>.ci")

# swell_fuzz_target(NAME ENTRY_LIBRARY MAX_LEN SOURCE...): a libFuzzer program fuzz_<kind>
# (inputs up to MAX_LEN bytes) and two ctests:
#   Fuzz.<kind>     label long     SWELL_FUZZ_RUNS inputs (at most SWELL_FUZZ_SECONDS)
#   Fuzz.<kind>.ci  label fuzz-ci  SWELL_FUZZ_CI_RUNS inputs (CI, tools/run-sanitized-tests.sh)
# Seeds: corpus/<kind>/ and regressions/<kind>/; dictionary <kind>.dict if it exists. Both tests
# fail on any crash, hang or sanitizer report (run_fuzz.sh).
function(swell_fuzz_target name entry max_len)
  if(NOT SWELL_FUZZ)
    return()
  endif()
  string(REGEX REPLACE "^fuzz_" "" kind "${name}")
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${entry} swell_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${kind} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${kind})
  set(script ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh)
  set(dict "")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}.dict)
    set(dict ${CMAKE_CURRENT_SOURCE_DIR}/${kind}.dict)
  endif()
  add_test(NAME Fuzz.${kind} COMMAND bash ${script} $<TARGET_FILE:${name}> ${CMAKE_CURRENT_BINARY_DIR}/${kind}-long
           ${SWELL_FUZZ_RUNS} ${SWELL_FUZZ_SECONDS} ${max_len} "${dict}" ${seeds})
  math(EXPR timeout "${SWELL_FUZZ_SECONDS} + 120")
  set_tests_properties(Fuzz.${kind} PROPERTIES LABELS long TIMEOUT ${timeout})
  add_test(NAME Fuzz.${kind}.ci COMMAND bash ${script} $<TARGET_FILE:${name}> ${CMAKE_CURRENT_BINARY_DIR}/${kind}-ci
           ${SWELL_FUZZ_CI_RUNS} 300 ${max_len} "${dict}" ${seeds})
  set_tests_properties(Fuzz.${kind}.ci PROPERTIES LABELS fuzz-ci TIMEOUT 400)
endfunction()

swell_fuzz_target(fuzz_config swell_fuzz_config_input 8192 fuzz_config.cpp)
# A checkpoint of the seed's 27 particles is about 100 kB; a mutation may grow it a little.
swell_fuzz_target(fuzz_checkpoint swell_fuzz_checkpoint_input 262144 fuzz_checkpoint.cpp)

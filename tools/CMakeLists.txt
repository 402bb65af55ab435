add_executable(swell swell/main.cpp swell/run_command.cpp swell/info_command.cpp)
target_link_libraries(swell PRIVATE swell::engine CLI11::CLI11 OpenMP::OpenMP_CXX swell_warnings)
install(TARGETS swell RUNTIME DESTINATION bin)

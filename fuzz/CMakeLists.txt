# libFuzzer target over the scenario loader (-DWCS_FUZZ=ON, clang only; see scripts/fuzz.sh).
add_executable(scenario_loader_fuzz scenario_loader_fuzz.cc)
target_link_libraries(scenario_loader_fuzz PRIVATE wcs::formats $<BUILD_INTERFACE:wcs_options>)
target_link_options(scenario_loader_fuzz PRIVATE -fsanitize=fuzzer)
set_target_properties(scenario_loader_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

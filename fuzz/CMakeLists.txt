# libFuzzer target over the scenario loader (-DWCS_FUZZ=ON, clang only; see scripts/fuzz.sh).
add_executable(scenario_loader_fuzz scenario_loader_fuzz.cc)
target_link_libraries(scenario_loader_fuzz PRIVATE wcs::formats $<BUILD_INTERFACE:wcs_options>)
target_link_options(scenario_loader_fuzz PRIVATE -fsanitize=fuzzer)
set_target_properties(scenario_loader_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# libFuzzer targets over the policy-file and checkpoint readers and over the sweep-file reader.
foreach(target policy_checkpoint_fuzz sweep_file_fuzz)
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE wcs::formats $<BUILD_INTERFACE:wcs_options>)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()

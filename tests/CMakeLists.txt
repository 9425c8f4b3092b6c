find_package(GTest REQUIRED)
include(GoogleTest)

# Shared helpers for tests; fixtures are found through compile definitions, never relative paths.
add_library(wcs_test_support STATIC support/test_support.cc support/paper_monte_carlo.cc)
target_link_libraries(wcs_test_support PUBLIC wcs_options wcs::common GTest::gtest Eigen3::Eigen)
set_target_properties(wcs_test_support PROPERTIES WCS_NO_FUZZ_COVERAGE ON)
target_compile_definitions(wcs_test_support PUBLIC
  WCS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  WCS_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  WCS_BINARY="$<TARGET_FILE:wcs>")
if(WCS_PCH)
  # The test executables reuse this library's precompiled header, so both are compiled the same
  # way: without CMake's -fPIC (libraries) and -fPIE (executables), i.e. the compiler's default
  # (a header precompiled with one is refused by a compile with the other).
  target_precompile_headers(wcs_test_support PRIVATE <gtest/gtest.h> <Eigen/Dense> <string> <vector>)
  set_target_properties(wcs_test_support PROPERTIES POSITION_INDEPENDENT_CODE OFF)
endif()

# wcs_add_test(path/without_extension LIBS...): one test executable per source file.
function(wcs_add_test source)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source}.cc)
  target_link_libraries(${name} PRIVATE wcs_test_support GTest::gtest_main ${ARGN})
  # A test compiled with other language options (OpenMP) cannot take the shared header: GCC
  # refuses it, clang 14 crashes on it.
  if(WCS_PCH AND NOT "OpenMP::OpenMP_CXX" IN_LIST ARGN)
    target_precompile_headers(${name} REUSE_FROM wcs_test_support)
    set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
  endif()
  set_target_properties(${name} PROPERTIES WCS_NO_FUZZ_COVERAGE ON)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(common)
add_subdirectory(plants)
add_subdirectory(channel)
add_subdirectory(policy)
add_subdirectory(rl)
add_subdirectory(formats)
add_subdirectory(studies)
add_subdirectory(app)
add_test(NAME IncludeGraph.NoLibraryIncludesAHeaderOfALibraryAboveIt COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/include_graph.py --check)
if(WCS_SIMD_KERNELS)
  get_property(wcs_simd_objects GLOBAL PROPERTY WCS_SIMD_OBJECTS)
  add_test(NAME SimdKernels.ObjectsDefineSymbolsOnlyInTheirTargetsNamespace
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_simd_objects.py ${wcs_simd_objects})
endif()

# The benchmark workloads (shared with `wcs bench`) and, when Google Benchmark is installed, the
# benchmark suite. Benchmarks are never part of ctest.
wcs_library(bench_workloads SOURCES workloads.cc PUBLIC wcs::rl)

if(WCS_BUILD_BENCH)
  if(NOT benchmark_FOUND)
    message(FATAL_ERROR "WCS_BUILD_BENCH is ON but Google Benchmark was not found (apt-get install libbenchmark-dev)")
  endif()
  add_executable(wcs_benchmarks wcs_benchmarks.cc)
  target_link_libraries(wcs_benchmarks PRIVATE wcs::bench_workloads benchmark::benchmark $<BUILD_INTERFACE:wcs_options>)
endif()

# The hand-written vector logarithm, sine/cosine and counter-based words against SLEEF
# (libsleef-dev) and Random123's Philox (librandom123-dev), on the avx512 and avx2 targets
# (docs/performance.md, "Libraries against the hand-written kernels").
if(WCS_BUILD_BENCH AND WCS_SIMD_KERNELS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(SLEEF QUIET IMPORTED_TARGET sleef)
  find_path(WCS_RANDOM123_INCLUDE_DIR Random123/philox.h)
  if(SLEEF_FOUND AND WCS_RANDOM123_INCLUDE_DIR)
    add_executable(wcs_library_benchmarks library_benchmarks.cc)
    wcs_simd_kernels(library_kernels library_kernels.cc INTO wcs_library_benchmarks OPTIONS -ffp-contract=off -I${WCS_RANDOM123_INCLUDE_DIR})
    target_link_libraries(wcs_library_benchmarks PRIVATE wcs::common PkgConfig::SLEEF benchmark::benchmark $<BUILD_INTERFACE:wcs_options>)
  else()
    message(STATUS "wcs: bench/wcs_library_benchmarks needs libsleef-dev and librandom123-dev (not found)")
  endif()
endif()

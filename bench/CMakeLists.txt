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

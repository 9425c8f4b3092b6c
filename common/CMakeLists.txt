# Errors and checks, the counter-based random streams, hashing: what every library may use.
wcs_library(common SOURCES random.cc hash.cc memory.cc simd.cc PUBLIC wcs_abi Eigen3::Eigen)
# The scalar and vector draws must round identically: no compiler-chosen fused multiply-adds.
# (Its own flags: it cannot take the library's precompiled header.)
set_source_files_properties(random.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off" SKIP_PRECOMPILE_HEADERS ON)
if(WCS_SIMD_KERNELS)
  # GCC's pre-allocation scheduler interleaves the draws' independent chains (off by default on
  # x86): 5-20% more draws per second on Zen 3. Scheduling moves instructions, never changes them.
  wcs_simd_kernels(common random_kernels.cc OPTIONS -ffp-contract=off
                   $<$<CXX_COMPILER_ID:GNU>:-fschedule-insns> $<$<CXX_COMPILER_ID:GNU>:-fsched-pressure>)
endif()

cmake_minimum_required(VERSION 3.18)
project(wcs VERSION 0.1.0 LANGUAGES CXX)

# Wireless control systems toolkit: plants on CVODE, fading channels, allocation policies,
# reinforcement learning. One static library per folder (docs/architecture.md), installed and
# exported as wcs::<folder> with find_package(wcs) (docs/library.md), and one thin executable.

option(WCS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(WCS_EIGEN_NAN_INIT "Initialise Eigen matrices with NaN to catch reads of unset values" OFF)
option(WCS_WERROR "Treat warnings as errors" OFF)
option(WCS_BUILD_TESTS "Build the GoogleTest suite" ON)
find_package(benchmark QUIET)
option(WCS_BUILD_BENCH "Build the Google Benchmark suite bench/wcs_benchmarks (needs libbenchmark-dev)" ${benchmark_FOUND})
option(WCS_FUZZ "Build the libFuzzer target fuzz/scenario_loader_fuzz (clang; implies ASan + UBSan)" OFF)
# The Python package (python/, docs/python.md): on when pybind11 is found, except in sanitizer
# builds (the interpreter is not built with the sanitizers). Debian's python3 is preferred over
# whatever python3 comes first on PATH: it is the one with python3-numpy and python3-pybind11.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the package is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(pybind11_FOUND AND NOT WCS_SANITIZE AND NOT WCS_FUZZ)
  set(WCS_PYTHON_DEFAULT ON)
else()
  set(WCS_PYTHON_DEFAULT OFF)
endif()
option(WCS_PYTHON "Build the Python package wcs (needs pybind11-dev, python3-dev, python3-numpy)" ${WCS_PYTHON_DEFAULT})
if(WCS_PYTHON)
  # The static libraries are linked into the extension module, a shared object. Without semantic
  # interposition GCC inlines as it does without -fPIC, so the numbers stay those of the
  # non-PIC build.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-fno-semantic-interposition)
  endif()
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# MPI for `mpirun -n K wcs sweep ...` (docs/sweeps.md); on by default when an MPI is found.
find_package(MPI QUIET COMPONENTS CXX)
option(WCS_MPI "Build wcs sweep with MPI (ranks take sweep runs from rank 0)" ${MPI_CXX_FOUND})
if(WCS_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()

# Instruction set. The network's matrix products run 2.3x faster with AVX2 + FMA than with the
# x86-64 baseline (SSE2), and 1.6x faster again with AVX-512, on the reference machine
# (docs/performance.md); "auto" (the default) uses x86-64-v4 or x86-64-v3, the best the build
# machine runs, "generic" keeps the baseline (portable binaries), anything else is passed to
# -march as is. Results of different targets agree within rounding (FMA contraction and vector
# widths change last bits), not bit for bit; on one build they never depend on the threads.
set(WCS_ARCH "auto" CACHE STRING "CPU target: auto, generic or a -march value")
set(WCS_MARCH "")
if(WCS_ARCH STREQUAL "auto")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v4")
  check_cxx_source_runs("int main() { __builtin_cpu_init(); return (__builtin_cpu_supports(\"avx512f\") && __builtin_cpu_supports(\"avx512bw\") && __builtin_cpu_supports(\"avx512dq\") && __builtin_cpu_supports(\"avx512vl\") && __builtin_cpu_supports(\"avx512cd\") && __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") && __builtin_cpu_supports(\"bmi2\")) ? 0 : 1; }"
                        WCS_HOST_RUNS_X86_64_V4)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
  check_cxx_source_runs("int main() { __builtin_cpu_init(); return (__builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") && __builtin_cpu_supports(\"bmi2\")) ? 0 : 1; }"
                        WCS_HOST_RUNS_X86_64_V3)
  unset(CMAKE_REQUIRED_FLAGS)
  if(WCS_HOST_RUNS_X86_64_V4)
    set(WCS_MARCH "x86-64-v4")
  elseif(WCS_HOST_RUNS_X86_64_V3)
    set(WCS_MARCH "x86-64-v3")
  endif()
elseif(NOT WCS_ARCH STREQUAL "generic")
  set(WCS_MARCH "${WCS_ARCH}")
endif()
if(WCS_MARCH)
  message(STATUS "wcs: compiling for -march=${WCS_MARCH} (WCS_ARCH=generic for portable binaries)")
endif()

# Settings every wcs target is built with: warnings, sanitizers, the internal include root. They
# stay in the build (wcs_options is linked privately); what a consumer must share with the
# libraries (C++17, the instruction set) is in wcs_abi, which is exported.
add_library(wcs_options INTERFACE)
target_include_directories(wcs_options INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_options(wcs_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                             -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual)
# The ABI every user of the libraries shares: C++17, and the instruction set the libraries were
# compiled for. Eigen's allocation alignment follows the instruction set (64 bytes with AVX-512,
# 16 with the baseline), so code that frees an Eigen matrix the libraries allocated must be
# compiled for the same target: the exported wcs::common carries -march to consumers.
add_library(wcs_abi INTERFACE)
target_compile_features(wcs_abi INTERFACE cxx_std_17)
target_link_libraries(wcs_options INTERFACE wcs_abi)
if(WCS_MARCH)
  target_compile_options(wcs_abi INTERFACE -march=${WCS_MARCH})
  # GCC 12's own AVX-512 headers trip -Wuninitialized and -Wmaybe-uninitialized inside Eigen's
  # kernels (_mm512_undefined_* in avx512fintrin.h, not our code); clang keeps both warnings on
  # our code in the -Werror CI build.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND WCS_MARCH MATCHES "v4|native|avx512")
    target_compile_options(wcs_options INTERFACE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()
if(WCS_WERROR)
  target_compile_options(wcs_options INTERFACE -Werror)
endif()
if(WCS_SANITIZE)
  target_compile_options(wcs_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                               -fno-sanitize-recover=undefined)
  # The instrumentation stops clang from vectorising the loops marked independent
  # (plants/cvode_integrator.cc), which it reports as a warning; that is expected there.
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    target_compile_options(wcs_options INTERFACE -Wno-pass-failed)
  endif()
  target_link_options(wcs_options INTERFACE -fsanitize=address,undefined)
endif()
if(WCS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "WCS_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Every library is instrumented for coverage and checked by ASan + UBSan; only the fuzz
  # executable links libFuzzer's main.
  target_compile_options(wcs_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                                               -fno-sanitize-recover=undefined)
  target_link_options(wcs_options INTERFACE -fsanitize=address,undefined)
endif()
if(WCS_EIGEN_NAN_INIT)
  target_compile_definitions(wcs_options INTERFACE EIGEN_INITIALIZE_MATRICES_BY_NAN)
endif()

# The version, as a generated public header (wcs/version.h).
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/include/wcs/version.h @ONLY)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(WCS_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/wcs)

# wcs_library(NAME SOURCES... [PUBLIC deps...] [PRIVATE deps...]): the library of one folder,
# target wcs_NAME, alias and exported name wcs::NAME. Public headers are include/wcs/NAME/*.h
# (installed); headers beside the sources are internal.
function(wcs_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(wcs_${name} STATIC ${ARG_SOURCES})
  add_library(wcs::${name} ALIAS wcs_${name})
  set_target_properties(wcs_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME wcs_${name})
  target_include_directories(wcs_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(wcs_${name} PUBLIC ${ARG_PUBLIC} PRIVATE $<BUILD_INTERFACE:wcs_options> ${ARG_PRIVATE})
  install(TARGETS wcs_${name} EXPORT wcsTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

add_subdirectory(common)
add_subdirectory(plants)
add_subdirectory(channel)
add_subdirectory(policy)
add_subdirectory(rl)
add_subdirectory(formats)
add_subdirectory(studies)
add_subdirectory(bench)
add_subdirectory(app)

# wcs::wcs: all of it.
add_library(wcs_all INTERFACE)
add_library(wcs::wcs ALIAS wcs_all)
set_target_properties(wcs_all PROPERTIES EXPORT_NAME wcs)
target_link_libraries(wcs_all INTERFACE wcs_common wcs_plants wcs_channel wcs_policy wcs_rl wcs_formats
                                        wcs_studies wcs_app)
set_target_properties(wcs_abi PROPERTIES EXPORT_NAME abi)
install(TARGETS wcs_abi wcs_all EXPORT wcsTargets)

# Installation: headers, the executable, the example scenarios, and the CMake package
# (find_package(wcs) gives wcs::wcs and the per-folder targets).
install(DIRECTORY include/wcs DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/include/wcs/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/wcs)
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/wcs/scenarios FILES_MATCHING PATTERN "*.yaml")
install(EXPORT wcsTargets NAMESPACE wcs:: DESTINATION ${WCS_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/wcsConfig.cmake.in ${PROJECT_BINARY_DIR}/wcsConfig.cmake
                              INSTALL_DESTINATION ${WCS_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/wcsConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/wcsConfig.cmake ${PROJECT_BINARY_DIR}/wcsConfigVersion.cmake
        DESTINATION ${WCS_INSTALL_CMAKEDIR})

if(WCS_FUZZ)
  add_subdirectory(fuzz)
endif()

if(WCS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(WCS_PYTHON)
  add_subdirectory(python)
endif()

cmake_minimum_required(VERSION 3.18)
project(wcs VERSION 0.1.0 LANGUAGES CXX)

# Wireless control systems toolkit: plants on CVODE, fading channels, allocation policies,
# reinforcement learning. One static library per folder (docs/architecture.md), installed and
# exported as wcs::<folder> with find_package(wcs) (docs/library.md), and one thin executable.

option(WCS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(WCS_EIGEN_NAN_INIT "Initialise Eigen matrices with NaN to catch reads of unset values" OFF)
option(WCS_WERROR "Treat warnings as errors" OFF)
option(WCS_BUILD_TESTS "Build the GoogleTest suite" ON)
# Precompiled headers: parsing Eigen (about 2.5 s) and GoogleTest (1.5 s) was half of most
# translation units' compile time. Each library precompiles Eigen once; the tests share one
# precompiled Eigen + GoogleTest (tests/CMakeLists.txt).
option(WCS_PCH "Precompile Eigen (libraries) and Eigen + GoogleTest (tests)" ON)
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

# Instruction sets. The libraries are compiled for one baseline, WCS_ARCH (default x86-64-v3:
# AVX2 + FMA, what every x86-64 machine of interest since 2015 runs; docs/performance.md says
# why not x86-64-v2), and the hot kernels with hand-written vector code once more per target
# (wcs_simd_kernels below: avx512 = x86-64-v4, avx2 = x86-64-v3), chosen at run time for the CPU
# (wcs/common/simd.h; WCS_SIMD_TARGET=scalar|avx2|avx512 forces a lower one). So one binary runs
# on AVX2 and AVX-512 machines and uses AVX-512 where it is. WCS_ARCH=generic compiles the rest
# for the x86-64 baseline (SSE2), "auto" for the best the build machine runs (x86-64-v4 here; not
# portable), anything else is passed to -march as is. Results of different baselines agree
# within rounding (FMA contraction changes last bits), not bit for bit; on one build they never
# depend on the threads.
set(WCS_ARCH "x86-64-v3" CACHE STRING "CPU baseline of the libraries: x86-64-v3 (default), generic, auto or a -march value")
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
  message(STATUS "wcs: libraries compiled for -march=${WCS_MARCH}")
endif()
# The per-target kernels (x86-64 with GCC or clang only; elsewhere the scalar code alone).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(WCS_SIMD_KERNELS ON)
  set(WCS_SIMD_TARGETS avx512 avx2)
  set(WCS_SIMD_FLAGS_avx512 -march=x86-64-v4 -mtune=generic)
  set(WCS_SIMD_FLAGS_avx2 -march=x86-64-v3 -mtune=generic)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12's AVX-512 headers trip these inside _mm512_undefined_* (not our code).
    list(APPEND WCS_SIMD_FLAGS_avx512 -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
  message(STATUS "wcs: kernels compiled for ${WCS_SIMD_TARGETS} and the baseline, chosen at run time")
else()
  set(WCS_SIMD_KERNELS OFF)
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
  # executable links libFuzzer's main. Targets with the property WCS_NO_FUZZ_COVERAGE (the test
  # executables, which no fuzzer runs) are checked by ASan + UBSan without the coverage
  # instrumentation, which costs about an eighth of their compile time.
  target_compile_options(wcs_options INTERFACE
    $<IF:$<BOOL:$<TARGET_PROPERTY:WCS_NO_FUZZ_COVERAGE>>,-fsanitize=address$<COMMA>undefined,-fsanitize=fuzzer-no-link$<COMMA>address$<COMMA>undefined>
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(wcs_options INTERFACE -fsanitize=address,undefined)
endif()
if(WCS_EIGEN_NAN_INIT)
  target_compile_definitions(wcs_options INTERFACE EIGEN_INITIALIZE_MATRICES_BY_NAN)
endif()

# The version, as a generated public header (wcs/version.h), and whether the per-target kernels
# are built (wcs/common/simd_config.h, included by wcs/common/simd.h; a header rather than a
# definition on every command line, which would change every object's compiler cache key).
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/include/wcs/version.h @ONLY)
if(WCS_SIMD_KERNELS)
  set(WCS_SIMD_KERNELS_VALUE 1)
else()
  set(WCS_SIMD_KERNELS_VALUE 0)
endif()
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/include/wcs/common/simd_config.h
     CONTENT "#pragma once\n// Generated by CMakeLists.txt: 1 when the per-target kernels are built.\n#define WCS_SIMD_KERNELS @WCS_SIMD_KERNELS_VALUE@\n" @ONLY)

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
  if(WCS_PCH)
    target_precompile_headers(wcs_${name} PRIVATE <Eigen/Dense> <string> <vector>)
  endif()
  install(TARGETS wcs_${name} EXPORT wcsTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# wcs_simd_kernels(NAME SOURCE [INTO target] [OPTIONS flags...]): SOURCE compiled once per target
# of WCS_SIMD_TARGETS into library wcs_NAME (or the target INTO names), with WCS_SIMD_NS=<target> (the namespace of its
# functions) and the target's -march after wcs_options' flags (not linked: its -march would come
# last and win). The objects are listed in WCS_SIMD_OBJECTS_<stem of SOURCE> for tests that
# compile the sources themselves. SOURCE must not instantiate out-of-line library templates
# (scripts/check_simd_objects.py, a ctest, checks that the objects define no shared symbols).
function(wcs_simd_kernels name source)
  cmake_parse_arguments(ARG "" "INTO" "OPTIONS" ${ARGN})
  if(NOT ARG_INTO)
    set(ARG_INTO wcs_${name})
  endif()
  get_filename_component(stem ${source} NAME_WE)
  set(objects "")
  foreach(t IN LISTS WCS_SIMD_TARGETS)
    set(obj wcs_${name}_${stem}_${t})
    add_library(${obj} OBJECT ${source})
    set_target_properties(${obj} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
    target_include_directories(${obj} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
    target_compile_definitions(${obj} PRIVATE WCS_SIMD_NS=${t} $<TARGET_PROPERTY:wcs_options,INTERFACE_COMPILE_DEFINITIONS>)
    target_compile_options(${obj} PRIVATE $<TARGET_PROPERTY:wcs_options,INTERFACE_COMPILE_OPTIONS> ${WCS_SIMD_FLAGS_${t}} ${ARG_OPTIONS})
    target_sources(${ARG_INTO} PRIVATE $<TARGET_OBJECTS:${obj}>)
    list(APPEND objects $<TARGET_OBJECTS:${obj}>)
  endforeach()
  set_property(GLOBAL APPEND PROPERTY WCS_SIMD_OBJECTS ${objects})
  set(WCS_SIMD_OBJECTS_${stem} ${objects} CACHE INTERNAL "per-target objects of ${source}")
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
install(FILES ${PROJECT_BINARY_DIR}/include/wcs/common/simd_config.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/wcs/common)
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

# A project of one's own that uses an installed wcs: two allocation policies (my_policies.h), a
# program comparing them with the built-in baselines, and the wcs command line with them added.
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/where/wcs/is/installed
#   cmake --build build-examples
cmake_minimum_required(VERSION 3.18)
project(wcs_examples LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# wcs::wcs brings the headers, C++17, the instruction set the libraries were built for and every
# dependency they need.
find_package(wcs REQUIRED)

add_executable(compare_policies compare_policies.cc)
target_link_libraries(compare_policies PRIVATE wcs::wcs)

add_executable(wcs-with-my-policies wcs_with_my_policies.cc)
target_link_libraries(wcs-with-my-policies PRIVATE wcs::wcs)

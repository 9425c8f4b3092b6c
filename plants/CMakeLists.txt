find_package(PkgConfig REQUIRED)
pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)

wcs_library(plants
  SOURCES plant.cc builtin_plants.cc expression_plant.cc expression_tape.cc cvode_integrator.cc cvode_batch_integrator.cc discretisation.cc linearisation.cc lqr.cc
  PUBLIC wcs::common Eigen3::Eigen
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared PkgConfig::MUPARSER OpenMP::OpenMP_CXX)

# glibc's vector math library (libmvec, part of libc6-dev): the batched CVODE integrator takes
# the pendulums' sines from it 2, 4 or 8 at a time (SSE2, AVX2, AVX-512 builds), and the
# expression tape its sines and cosines; without it, std::sin and std::cos.
find_library(WCS_LIBMVEC mvec)
if(WCS_LIBMVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  # By name once installed: the library's path on the build machine is not that of every user.
  target_link_libraries(wcs_plants PRIVATE $<BUILD_INTERFACE:${WCS_LIBMVEC}> $<INSTALL_INTERFACE:mvec>)
  set_source_files_properties(cvode_batch_integrator.cc expression_tape.cc PROPERTIES COMPILE_DEFINITIONS WCS_HAVE_LIBMVEC=1)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)

add_library(wcs_plants STATIC
  plant.cc
  builtin_plants.cc
  expression_plant.cc
  cvode_integrator.cc
  discretisation.cc
  linearisation.cc
  lqr.cc)
add_library(wcs::plants ALIAS wcs_plants)
target_link_libraries(wcs_plants
  PUBLIC wcs_options Eigen3::Eigen
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared PkgConfig::MUPARSER OpenMP::OpenMP_CXX)

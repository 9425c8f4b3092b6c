# The command-line front end: flags, printing, calling the libraries. wcs::app is the library of
# the commands (a program may register its own policies and run them, docs/library.md); the wcs
# executable is its main.
wcs_library(app
  SOURCES cli.cc cli_util.cc commands.cc cmd_discretise.cc cmd_simulate.cc cmd_train.cc cmd_evaluate.cc cmd_reproduce.cc
          cmd_bench.cc cmd_scenario.cc cmd_sweep.cc learner_flags.cc cmd_linearisation_study.cc cmd_dp.cc progress.cc
  PUBLIC wcs::studies wcs::formats wcs::rl
  PRIVATE wcs::bench_workloads Boost::program_options yaml-cpp)
if(WCS_MPI)
  target_compile_definitions(wcs_app PRIVATE WCS_HAVE_MPI=1)
  target_link_libraries(wcs_app PRIVATE MPI::MPI_CXX)
endif()
add_executable(wcs main.cc)
target_link_libraries(wcs PRIVATE wcs_app $<BUILD_INTERFACE:wcs_options>)
set_target_properties(wcs PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS wcs RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

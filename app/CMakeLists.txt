add_library(wcs_app STATIC
  scenario_io.cc
  output.cc
  cli_util.cc
  commands.cc
  cmd_discretise.cc
  cmd_simulate.cc
  cmd_train.cc
  cmd_evaluate.cc
  cmd_reproduce.cc
  cmd_bench.cc
  cmd_scenario.cc
  cmd_sweep.cc
  sweep.cc
  learner_io.cc
  learner_flags.cc
  policy_io.cc
  train_job.cc
  checkpoint.cc
  evaluate_job.cc
  figures.cc
  linearisation_study.cc
  cmd_linearisation_study.cc)
target_compile_definitions(wcs_app PRIVATE WCS_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
target_link_libraries(wcs_app PUBLIC wcs_options wcs::rl wcs::bench_workloads yaml-cpp nlohmann_json::nlohmann_json
                              Boost::program_options)
target_link_libraries(wcs_app PRIVATE OpenMP::OpenMP_CXX)  # linearisation_study.cc
add_executable(wcs main.cc)
target_link_libraries(wcs PRIVATE wcs_app)
set_target_properties(wcs PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(WCS_MPI)
  target_compile_definitions(wcs_app PRIVATE WCS_HAVE_MPI=1)
  target_link_libraries(wcs_app PRIVATE MPI::MPI_CXX)
endif()

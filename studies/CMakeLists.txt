# Whole pieces of work that write a results folder: training jobs, the linearisation study,
# sweeps, figures.
wcs_library(studies
  SOURCES training.cc simulation.cc reproduce.cc linearisation_study.cc linearisation_run.cc sweep.cc sweep_runner.cc figures.cc report.cc
  PUBLIC wcs::formats wcs::rl
  PRIVATE nlohmann_json::nlohmann_json yaml-cpp OpenMP::OpenMP_CXX)
# The source tree's scenarios, the last place FindScenario looks (reproduce.h).
target_compile_definitions(wcs_studies PRIVATE WCS_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

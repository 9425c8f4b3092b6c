# Whole pieces of work that write a results folder: training jobs, the linearisation study,
# sweeps, figures.
wcs_library(studies
  SOURCES training.cc simulation.cc linearisation_study.cc sweep.cc figures.cc
  PUBLIC wcs::formats wcs::rl
  PRIVATE nlohmann_json::nlohmann_json yaml-cpp OpenMP::OpenMP_CXX)

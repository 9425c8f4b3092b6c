# The wireless control system as an environment; simulation, evaluation, REINFORCE.
wcs_library(rl
  SOURCES scenario.cc environment.cc vector_env.cc simulate.cc evaluate.cc statistics.cc adam.cc reinforce.cc critic.cc ppo.cc actor_critic.cc policy_registry.cc presets.cc dp.cc
  PUBLIC wcs::plants wcs::channel wcs::policy wcs::common Eigen3::Eigen
  PRIVATE OpenMP::OpenMP_CXX)
if(WCS_SIMD_KERNELS)
  wcs_simd_kernels(rl step_kernels.cc)
endif()

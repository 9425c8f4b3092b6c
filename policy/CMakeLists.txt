# Allocation policies: the batched interface, the baselines, the myopic water-filling, the
# network and its action distributions. Knows nothing of plants or channels.
wcs_library(policy
  SOURCES policy.cc baselines.cc myopic_optimal.cc mlp.cc gemm.cc gaussian_softmax.cc water_fill_head.cc dirichlet.cc learned_policy.cc dp_policy.cc scheduling_baselines.cc scheduling_head.cc deep_set.cc
  PUBLIC wcs::common Eigen3::Eigen)
if(WCS_SIMD_KERNELS)
  wcs_simd_kernels(policy gemm_kernels.cc)
  wcs_simd_kernels(policy water_fill_kernels.cc OPTIONS -ffp-contract=off)
endif()

# Allocation policies: the batched interface, the baselines, the myopic water-filling, the
# network and its action distributions. Knows nothing of plants or channels.
wcs_library(policy
  SOURCES policy.cc baselines.cc myopic_optimal.cc mlp.cc gemm.cc gaussian_softmax.cc dirichlet.cc learned_policy.cc deep_set.cc dp_policy.cc
  PUBLIC wcs::common Eigen3::Eigen)

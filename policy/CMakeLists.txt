add_library(wcs_policy STATIC
  policy.cc
  baselines.cc
  myopic_optimal.cc
  mlp.cc
  gemm.cc
  gaussian_softmax.cc
  dirichlet.cc
  learned_policy.cc)
add_library(wcs::policy ALIAS wcs_policy)
target_link_libraries(wcs_policy PUBLIC wcs_options wcs::plants wcs::channel Eigen3::Eigen)

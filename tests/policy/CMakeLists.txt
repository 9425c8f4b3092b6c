wcs_add_test(mlp_test wcs::policy)
wcs_add_test(gemm_test wcs::policy)
wcs_add_test(gaussian_softmax_test wcs::policy)
wcs_add_test(learned_policy_test wcs::policy)
wcs_add_test(deep_set_test wcs::policy)
wcs_add_test(myopic_optimal_test wcs::policy)
wcs_add_test(dirichlet_test wcs::policy)
wcs_add_test(learned_policy_heads_test wcs::policy)
wcs_add_test(baselines_test wcs::policy)

# Built from the policy sources themselves with Eigen's runtime heap check (and assertions on, even
# in Release), so it cannot link the already-compiled wcs::policy.
wcs_add_test(no_allocation_test wcs::common)
target_sources(no_allocation_test PRIVATE ${PROJECT_SOURCE_DIR}/policy/mlp.cc ${PROJECT_SOURCE_DIR}/policy/gemm.cc
                                          ${PROJECT_SOURCE_DIR}/policy/gaussian_softmax.cc ${WCS_SIMD_OBJECTS_gemm_kernels})
target_compile_definitions(no_allocation_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# Eigen must be compiled with EIGEN_RUNTIME_NO_MALLOC here, not taken precompiled without it.
set_target_properties(no_allocation_test PROPERTIES DISABLE_PRECOMPILE_HEADERS ON)
target_compile_options(no_allocation_test PRIVATE -UNDEBUG)
wcs_add_test(scheduling_head_test wcs::policy)
wcs_add_test(scheduling_baselines_test wcs::policy)
wcs_add_test(graph_pool_test wcs::policy)
wcs_add_test(water_fill_columns_test wcs::policy)
wcs_add_test(water_fill_head_test wcs::policy)

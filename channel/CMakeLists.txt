add_library(wcs_channel STATIC random.cc channel.cc)
add_library(wcs::channel ALIAS wcs_channel)
target_link_libraries(wcs_channel PUBLIC wcs_options Eigen3::Eigen)
# The scalar and vector draws must round identically: no compiler-chosen fused multiply-adds.
set_source_files_properties(random.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

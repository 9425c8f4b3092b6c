wcs_add_test(random_test wcs::common)
wcs_add_test(hash_test wcs::common)
wcs_add_test(simd_test wcs::common)

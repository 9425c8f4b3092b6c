wcs_add_test(random_test wcs::common)

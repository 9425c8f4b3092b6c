wcs_add_test(environment_test wcs::rl)
wcs_add_test(simulate_test wcs::rl)
wcs_add_test(reinforce_test wcs::rl)
wcs_add_test(presets_test wcs::rl wcs::formats)

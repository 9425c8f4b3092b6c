wcs_add_test(cli_test wcs::app)
wcs_add_test(reliability_test wcs::app)
wcs_add_test(example_scenarios_test wcs::app)
wcs_add_test(extension_test wcs::app)

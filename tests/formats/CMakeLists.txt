wcs_add_test(scenario_file_test wcs::formats)
wcs_add_test(scenario_compose_test wcs::formats)
wcs_add_test(fuzz_regression_test wcs::formats)
wcs_add_test(results_test wcs::formats nlohmann_json::nlohmann_json)

wcs_add_test(channel_test wcs::channel)
wcs_add_test(channel_model_test wcs::channel)

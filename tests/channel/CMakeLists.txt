wcs_add_test(channel_test wcs::channel)

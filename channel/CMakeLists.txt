# The channel model: fading, packet success, observation noise at the access point.
wcs_library(channel SOURCES channel.cc PUBLIC wcs::common Eigen3::Eigen)

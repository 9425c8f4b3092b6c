# The channel model: fading, packet success, observation noise at the access point.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)
wcs_library(channel SOURCES channel.cc channel_model.cc PUBLIC wcs::common Eigen3::Eigen PRIVATE PkgConfig::MUPARSER)

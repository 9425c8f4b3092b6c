#include "wcs/channel/channel.h"

#include <cmath>

#include "wcs/common/check.h"

namespace wcs::channel {

void ChannelSpec::Validate() const {
  WCS_REQUIRE(!fading_rate.empty(), "channel: at least one plant is needed");
  for (std::size_t i = 0; i < fading_rate.size(); ++i)
    WCS_REQUIRE(std::isfinite(fading_rate[i]) && fading_rate[i] > 0,
                "fading_rate of plant " << i + 1 << " must be > 0, got " << fading_rate[i]);
  WCS_REQUIRE(std::isfinite(observation_state_variance) && observation_state_variance >= 0,
              "observation.state_variance must be >= 0, got " << observation_state_variance);
  WCS_REQUIRE(std::isfinite(observation_fading_variance) && observation_fading_variance >= 0,
              "observation.fading_variance must be >= 0, got " << observation_fading_variance);
}

}  // namespace wcs::channel

#include "wcs/channel/channel.h"

#include <cmath>

#include "wcs/common/check.h"

namespace wcs::channel {

using random::Purpose;

Keys::Keys(int capacity) {
  WCS_CHECK(capacity > 0, "channel keys: capacity must be > 0, got " << capacity);
  for (auto* k : {&fading, &observe_state, &observe_fading, &packet}) k->resize(capacity);
}

void Keys::Reset(std::uint64_t seed, std::uint64_t first_episode, int n) {
  WCS_CHECK(n > 0 && n <= capacity(), "channel keys: " << n << " episodes do not fit capacity " << capacity());
  for (int e = 0; e < n; ++e) {
    const std::uint64_t ep = first_episode + e;
    fading[e] = random::EpisodeKey(seed, Purpose::kFading, ep);
    observe_state[e] = random::EpisodeKey(seed, Purpose::kObserveState, ep);
    observe_fading[e] = random::EpisodeKey(seed, Purpose::kObserveFading, ep);
    packet[e] = random::EpisodeKey(seed, Purpose::kPacket, ep);
  }
}

Channel::Channel(std::vector<double> fading_rate, double observation_state_variance,
                 double observation_fading_variance)
    : state_variance_(observation_state_variance), fading_variance_(observation_fading_variance) {
  WCS_REQUIRE(!fading_rate.empty(), "channel: at least one plant is needed");
  for (std::size_t i = 0; i < fading_rate.size(); ++i)
    WCS_REQUIRE(std::isfinite(fading_rate[i]) && fading_rate[i] > 0,
                "fading_rate of plant " << i + 1 << " must be > 0, got " << fading_rate[i]);
  WCS_REQUIRE(std::isfinite(state_variance_) && state_variance_ >= 0,
              "observation.state_variance must be >= 0, got " << state_variance_);
  WCS_REQUIRE(std::isfinite(fading_variance_) && fading_variance_ >= 0,
              "observation.fading_variance must be >= 0, got " << fading_variance_);
  fading_rate_ = Eigen::Map<const Vector>(fading_rate.data(), static_cast<Eigen::Index>(fading_rate.size()));
  state_sd_ = std::sqrt(state_variance_);
  fading_sd_ = std::sqrt(fading_variance_);
}

void Channel::PacketOutcomes(const Eigen::Ref<const Matrix>& h, const Eigen::Ref<const Matrix>& p,
                             const Eigen::Ref<const Matrix>& e1, Eigen::Ref<Matrix> success) {
  const Eigen::Index m = h.rows(), n = h.cols();
  WCS_CHECK(p.rows() == m && p.cols() == n && e1.rows() == m && e1.cols() == n && success.rows() == m &&
                success.cols() == n,
            "PacketOutcomes: bad sizes");
  for (Eigen::Index e = 0; e < n; ++e)
    for (Eigen::Index i = 0; i < m; ++i) success(i, e) = PacketArrives(h(i, e), p(i, e), e1(i, e)) ? 1.0 : 0.0;
}

}  // namespace wcs::channel

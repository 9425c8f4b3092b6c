#include "wcs/channel/channel.h"

#include <cmath>

#include "wcs/common/check.h"

namespace wcs::channel {

using random::Purpose;

namespace {

// out = a + s * b entry by entry (out = a when s = 0, b not read; b may be out): one loop over
// all entries when all three are contiguous (whole columns, the environment's buffers), else
// column by column.
void AddScaled(const Eigen::Ref<const Matrix>& a, double s, const Eigen::Ref<const Matrix>& b,
               Eigen::Ref<Matrix> out) {
  const Eigen::Index rows = a.rows(), cols = a.cols();
  const bool flat = a.outerStride() == rows && out.outerStride() == rows && (s == 0 || b.outerStride() == rows);
  const Eigen::Index len = flat ? rows * cols : rows, blocks = flat ? 1 : cols;
  for (Eigen::Index c = 0; c < blocks; ++c) {
    const double* ac = a.data() + c * a.outerStride();
    double* oc = out.data() + c * out.outerStride();
    if (s > 0) {
      const double* bc = b.data() + c * b.outerStride();
      for (Eigen::Index j = 0; j < len; ++j) oc[j] = ac[j] + s * bc[j];
    } else {
      for (Eigen::Index j = 0; j < len; ++j) oc[j] = ac[j];
    }
  }
}

}  // namespace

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

void Channel::DrawFading(const Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> h) const {
  const int m = this->m();
  WCS_CHECK(h.rows() == m && h.cols() >= n && n <= keys.capacity(), "DrawFading: bad sizes");
  random::Exponentials(keys.fading.data(), step, n, m, h.data(), h.outerStride());
  const double* rate = fading_rate_.data();
  for (int e = 0; e < n; ++e) {
    double* he = h.col(e).data();
    for (int i = 0; i < m; ++i) he[i] /= rate[i];
  }
}

void Channel::ObserveFading(const Keys& keys, std::uint64_t step, const Eigen::Ref<const Matrix>& h,
                            Eigen::Ref<Matrix> h_obs) const {
  const int m = this->m(), n = static_cast<int>(h.cols());
  WCS_CHECK(h.rows() == m && h_obs.rows() == m && h_obs.cols() == n && n <= keys.capacity(),
            "ObserveFading: bad sizes");
  const double sh = fading_sd_;
  if (sh > 0) random::Normals(keys.observe_fading.data(), step, n, m, h_obs.data(), h_obs.outerStride());
  AddScaled(h, sh, h_obs, h_obs);
}

void Channel::DrawStateNoise(const Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> noise) const {
  WCS_CHECK(noise.cols() >= n && n <= keys.capacity(), "DrawStateNoise: bad sizes");
  if (state_sd_ > 0)
    random::Normals(keys.observe_state.data(), step, n, static_cast<int>(noise.rows()), noise.data(),
                    noise.outerStride());
}

void Channel::ObserveStates(const Eigen::Ref<const Matrix>& x, const Eigen::Ref<const Matrix>& noise,
                            Eigen::Ref<Matrix> x_obs) const {
  const Eigen::Index nx = x.rows(), n = x.cols();
  WCS_CHECK(x_obs.rows() == nx && x_obs.cols() == n && (state_sd_ == 0 || (noise.rows() == nx && noise.cols() == n)),
            "ObserveStates: bad sizes");
  AddScaled(x, state_sd_, noise, x_obs);
}

void Channel::DrawPacketExponentials(const Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> e1) const {
  WCS_CHECK(e1.rows() == m() && e1.cols() >= n && n <= keys.capacity(), "DrawPacketExponentials: bad sizes");
  random::Exponentials(keys.packet.data(), step, n, m(), e1.data(), e1.outerStride());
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

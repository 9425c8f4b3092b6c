#include "wcs/channel/channel.h"

#include <cmath>

#include "wcs/common/check.h"

namespace wcs::channel {

using random::Purpose;

Keys::Keys(int capacity) {
  WCS_CHECK(capacity > 0, "channel keys: capacity must be > 0, got " << capacity);
  for (auto* k : {&fading, &observe_state, &observe_fading, &packet, &innovation, &shadowing}) k->resize(capacity);
}

void Keys::Reset(std::uint64_t seed, std::uint64_t first_episode, int n, int repeat) {
  WCS_CHECK(n > 0 && n <= capacity(), "channel keys: " << n << " episodes do not fit capacity " << capacity());
  WCS_CHECK(repeat >= 1, "channel keys: repeat must be >= 1, got " << repeat);
  for (int e = 0; e < n; ++e) {
    const std::uint64_t ep = first_episode + static_cast<std::uint64_t>(e / repeat);
    fading[e] = random::EpisodeKey(seed, Purpose::kFading, ep);
    observe_state[e] = random::EpisodeKey(seed, Purpose::kObserveState, ep);
    observe_fading[e] = random::EpisodeKey(seed, Purpose::kObserveFading, ep);
    packet[e] = random::EpisodeKey(seed, Purpose::kPacket, ep);
    innovation[e] = random::EpisodeKey(seed, Purpose::kFadingInnovation, ep);
    shadowing[e] = random::EpisodeKey(seed, Purpose::kShadowing, ep);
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

Channel::Channel(std::vector<double> fading_rate, double observation_state_variance,
                 double observation_fading_variance, ChannelModel model, double p_max)
    : Channel(std::move(fading_rate), observation_state_variance, observation_fading_variance) {
  const int m = this->m();
  model_ = std::move(model);
  p_max_ = p_max;
  const ChannelModel& c = model_;
  auto per_plant = [&](const char* key, const std::vector<double>& v) {
    WCS_REQUIRE_AT(key, v.empty() || static_cast<int>(v.size()) == m,
                   "expected one value per plant (" << m << "), got " << v.size());
  };
  per_plant("channel.fading.correlation", c.correlation);
  per_plant("channel.fading.distance", c.distance);
  WCS_REQUIRE_AT("channel.fading.correlation", c.correlation.empty() || c.fading == FadingModel::kGaussMarkov,
                 "expected no correlation with model iid-exponential (use model: gauss-markov), got "
                     << c.correlation.size() << " values");
  for (double r : c.correlation)
    WCS_REQUIRE_AT("channel.fading.correlation", std::isfinite(r) && r >= 0 && r < 1,
                   "expected a correlation rho in [0, 1), got " << r);
  WCS_REQUIRE_AT("channel.fading.shadowing_db", std::isfinite(c.shadowing_db) && c.shadowing_db >= 0 && c.shadowing_db <= 30,
                 "expected a standard deviation in dB in [0, 30], got " << c.shadowing_db);
  for (double d : c.distance)
    WCS_REQUIRE_AT("channel.fading.distance", std::isfinite(d) && d > 0 && d <= 1e6,
                   "expected a distance in (0, 1e6] (reference distance 1), got " << d);
  WCS_REQUIRE_AT("channel.fading.path_loss_exponent",
                 std::isfinite(c.path_loss_exponent) && c.path_loss_exponent >= 0 && c.path_loss_exponent <= 10,
                 "expected an exponent in [0, 10], got " << c.path_loss_exponent);
  if (c.success == SuccessModel::kSinrThreshold) {
    WCS_REQUIRE_AT("channel.success.threshold", std::isfinite(c.threshold) && c.threshold > 0,
                   "expected an SINR threshold gamma > 0, got " << c.threshold);
    WCS_REQUIRE_AT("channel.success.noise", std::isfinite(c.noise) && c.noise >= 0,
                   "expected a noise power sigma2 >= 0, got " << c.noise);
  }
  if (c.success == SuccessModel::kExpression) SuccessExpression check(c.expression, p_max_);
  if (c.interference.size() != 0) {
    const char* key = "channel.interference.gains";
    WCS_REQUIRE_AT(key, c.interference.rows() == m && c.interference.cols() == m,
                   "expected an " << m << " x " << m << " gain matrix (one row and column per plant), got "
                                  << c.interference.rows() << " x " << c.interference.cols());
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        const double g = c.interference(i, j);
        WCS_REQUIRE_AT(key, std::isfinite(g) && g >= 0 && (i != j || g == 0),
                       (i == j ? "expected a zero diagonal (a plant does not interfere with itself)"
                               : "expected gains >= 0")
                           << ", got " << g << " in row " << i + 1 << ", column " << j + 1);
      }
    WCS_REQUIRE_AT("channel.interference", c.success != SuccessModel::kExponential,
                   "expected a success law that sees interference (sinr-threshold or expression), got the "
                   "exponential law, which does not");
  }
  paper_ = c.IsPaperChannel();
  rho_ = Vector::Zero(m);
  for (int i = 0; i < m && !c.correlation.empty(); ++i) rho_[i] = c.correlation[i];
  innovation_sd_ = (1.0 - rho_.array().square()).sqrt();
  const std::vector<double> a = c.PathGains(m);
  path_gain_ = Eigen::Map<const Vector>(a.data(), m);
  scaled_ = !c.distance.empty() || c.shadowing_db > 0;
}

void Channel::StartEpisodes(Keys& keys, int n) const {
  if (paper_) return;
  const int m = this->m(), cap = keys.capacity();
  WCS_CHECK(n <= cap, "StartEpisodes: bad sizes");
  if (model_.fading == FadingModel::kGaussMarkov && keys.gain.rows() != 2 * m) {
    keys.gain.setZero(2 * m, cap);
    keys.innovation_draw.setZero(2 * m, cap);
  }
  keys.next_step = 0;
  if (scaled_) {
    if (keys.scale.rows() != m) keys.scale.setOnes(m, cap);
    std::vector<double> z(m);
    const double k = model_.shadowing_db * std::log(10.0) / 10.0;  // s = exp(k z)
    for (int e = 0; e < n; ++e) {
      if (model_.shadowing_db > 0) random::RandomStream(keys.shadowing[e], 0).Normals(z.data(), m);
      for (int i = 0; i < m; ++i)
        keys.scale(i, e) = path_gain_[i] * (model_.shadowing_db > 0 ? std::exp(k * z[i]) : 1.0);
    }
  }
  if (model_.interference.size() != 0 && keys.interference.rows() != m) keys.interference.setZero(m, cap);
  if (model_.success == SuccessModel::kExpression && !keys.expression)
    keys.expression = std::make_shared<const SuccessExpression>(model_.expression, p_max_);
}

void Channel::DrawModelFading(Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> h) const {
  const int m = this->m();
  WCS_CHECK(h.rows() == m && h.cols() >= n && n <= keys.capacity(), "DrawFading: bad sizes");
  const double* rate = fading_rate_.data();
  if (model_.fading == FadingModel::kGaussMarkov) {
    WCS_CHECK(keys.gain.rows() == 2 * m, "DrawFading: StartEpisodes was not called");
    WCS_CHECK(step == 0 || step == keys.next_step,
              "DrawFading: Gauss-Markov fading draws steps in order, expected step " << keys.next_step << ", got " << step);
    random::Normals(keys.innovation.data(), step, n, 2 * m, keys.innovation_draw.data(), 2 * m);
    const double r2 = std::sqrt(0.5);
    for (int e = 0; e < n; ++e) {
      double* g = keys.gain.col(e).data();
      const double* z = keys.innovation_draw.col(e).data();
      double* he = h.col(e).data();
      for (int i = 0; i < m; ++i) {
        const double er = r2 * z[2 * i], ei = r2 * z[2 * i + 1];
        if (step == 0) {
          g[2 * i] = er;
          g[2 * i + 1] = ei;
        } else {
          g[2 * i] = rho_[i] * g[2 * i] + innovation_sd_[i] * er;
          g[2 * i + 1] = rho_[i] * g[2 * i + 1] + innovation_sd_[i] * ei;
        }
        he[i] = (g[2 * i] * g[2 * i] + g[2 * i + 1] * g[2 * i + 1]) / rate[i];
      }
    }
    keys.next_step = step + 1;
  } else {
    random::Exponentials(keys.fading.data(), step, n, m, h.data(), h.outerStride());
    for (int e = 0; e < n; ++e) {
      double* he = h.col(e).data();
      for (int i = 0; i < m; ++i) he[i] /= rate[i];
    }
  }
  if (scaled_) {
    WCS_CHECK(keys.scale.rows() == m, "DrawFading: StartEpisodes was not called");
    for (int e = 0; e < n; ++e)
      for (int i = 0; i < m; ++i) h(i, e) *= keys.scale(i, e);
  }
}

void Channel::Outcomes(Keys& keys, const Eigen::Ref<const Matrix>& h, const Eigen::Ref<const Matrix>& p,
                       const Eigen::Ref<const Matrix>& e1, Eigen::Ref<Matrix> success) const {
  if (model_.success == SuccessModel::kExponential) {
    PacketOutcomes(h, p, e1, success);
    return;
  }
  const Eigen::Index m = h.rows(), n = h.cols();
  WCS_CHECK(m == this->m() && p.rows() == m && p.cols() == n && e1.rows() == m && e1.cols() == n &&
                success.rows() == m && success.cols() == n && n <= keys.capacity(),
            "Outcomes: bad sizes");
  const bool interfere = model_.interference.size() != 0;
  if (interfere) {
    WCS_CHECK(keys.interference.rows() == m, "Outcomes: StartEpisodes was not called");
    Interference(model_.interference, p, keys.interference.leftCols(n));
  }
  if (model_.success == SuccessModel::kExpression)
    WCS_CHECK(keys.expression != nullptr, "Outcomes: StartEpisodes was not called");
  const double gamma = model_.threshold, sigma2 = model_.noise;
  for (Eigen::Index e = 0; e < n; ++e)
    for (Eigen::Index i = 0; i < m; ++i) {
      const double I = interfere ? keys.interference(i, e) : 0.0;
      const double hi = h(i, e), pi = p(i, e);
      bool ok;
      if (model_.success == SuccessModel::kSinrThreshold) {
        ok = pi > 0 && hi * pi > 0 && hi * pi >= gamma * (sigma2 + I);
      } else {
        const double q = (*keys.expression)(hi, pi, I);
        ok = e1(i, e) < -std::log1p(-q);  // probability q; q = 1 - exp(-h p) is the exponential law
      }
      success(i, e) = ok ? 1.0 : 0.0;
    }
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

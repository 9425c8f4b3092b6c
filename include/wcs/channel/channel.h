#pragma once
// The shared wireless medium: fading, packet success and observation noise at the access point,
// for m plants and a batch of N episodes (one column per episode).
//
// The model ("Model", constant, shared by all threads) is a Channel; the per-batch state
// ("Data") is a Keys, the step-independent parts of each episode's random streams. Every draw is
// a pure function of (seed, purpose, episode, step) (wcs/common/random.h), with these purposes;
// within a stream the draws are taken in plant order (or state-entry order), whole columns at once:
//
//   fading               h(i, e)     = E / lambda_i,  E ~ Exp(1)   Purpose::kFading,        m draws
//   observed fading      h_obs(i, e) = h(i, e) + s_h Z                Purpose::kObserveFading, m draws
//   observed state       x_obs(j, e) = x(j, e) + s_x Z                Purpose::kObserveState,  nx draws
//   packet               arrives iff e1(i, e) < h(i, e) p(i, e),      Purpose::kPacket,        m draws
//                        e1 ~ Exp(1), probability 1 - exp(-h p)
//
// with Z ~ N(0, 1), s_h = sqrt(observation fading variance), s_x = sqrt(observation state
// variance). A stream with a zero standard deviation is not drawn at all. These purposes, their
// order and lengths are part of the reproducibility contract: changing them changes every result.
//
// The channel model options (wcs/channel/channel_model.h, docs/channel-models.md) draw from
// purposes of their own, so that the paper's channel keeps its numbers:
//
//   Gauss-Markov innovations  (Re e_i, Im e_i) = (Z_2i, Z_2i+1) / sqrt(2)   Purpose::kFadingInnovation,
//                             2m Normal() draws per step; at step 0 they are g_0 itself
//   shadowing                 z_i, 10 log10 s_i = sigma_dB z_i             Purpose::kShadowing, step 0,
//                             m Normal() draws per episode (drawn by StartEpisodes)
//
// Gauss-Markov fading has state: the gains g of each (plant, episode) live in the Keys, so a
// batch's steps must be drawn in order 0, 1, 2, ... (DrawFading checks it).

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "wcs/channel/channel_model.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::channel {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

/// Packet success probability q(h, p) = 1 - exp(-h p) (the paper's law), for h, p >= 0.
/// Computed as -expm1(-h p) to keep accuracy at small h p. Negative products give 0.
inline double SuccessProbability(double h, double p) {
  const double hp = h * p;
  return hp > 0.0 ? -std::expm1(-hp) : 0.0;
}

/// One packet outcome from a unit-exponential draw e1 ~ Exp(1): it arrives iff e1 < h p, an
/// event of probability 1 - exp(-h p) = SuccessProbability(h, p). Comparing with an exponential
/// avoids a uniform draw plus expm1 per packet; for a fixed draw more power never loses a packet
/// that less power delivered (the coupling common random numbers rely on). h p <= 0 or NaN: lost.
inline bool PacketArrives(double h, double p, double e1) {
  const double hp = h * p;
  return (hp > 0.0) & (e1 < hp);  // no branch: the outcome is a coin flip, a branch mispredicts
}

/// Expected success probability over Exp(lambda) fading at power p: E[1 - e^{-hp}] = p/(lambda+p).
inline double MeanSuccessProbability(double lambda, double p) { return p / (lambda + p); }

/// The per-episode stream keys of a batch of up to `capacity` episodes (the channel's "Data"):
/// episode e of the batch is global episode first_episode + e, and its keys are
/// random::EpisodeKey(seed, purpose, first_episode + e) for the four channel purposes.
class Keys {
 public:
  Keys() = default;
  explicit Keys(int capacity);

  /// Sets the keys of n <= capacity() episodes starting at global index first_episode. With
  /// repeat = r > 1, r consecutive columns share one episode's keys (column e is global episode
  /// first_episode + e / r): the paired rollouts of learner.baseline = paired.
  void Reset(std::uint64_t seed, std::uint64_t first_episode, int n, int repeat = 1);

  int capacity() const { return static_cast<int>(fading.size()); }

  std::vector<random::EpisodeKey> fading;          ///< Purpose::kFading
  std::vector<random::EpisodeKey> observe_state;   ///< Purpose::kObserveState
  std::vector<random::EpisodeKey> observe_fading;  ///< Purpose::kObserveFading
  std::vector<random::EpisodeKey> packet;          ///< Purpose::kPacket
  std::vector<random::EpisodeKey> innovation;      ///< Purpose::kFadingInnovation
  std::vector<random::EpisodeKey> shadowing;       ///< Purpose::kShadowing

  // State of the channel model options, sized and set by Channel::StartEpisodes (untouched for
  // the paper's channel).
  Matrix gain;          ///< Gauss-Markov g: (Re g_i, Im g_i) in rows 2i, 2i+1, 2m x capacity
  Matrix innovation_draw;  ///< this step's 2m normal draws per episode, 2m x capacity
  Matrix scale;         ///< a_i s_i, path loss times shadowing, m x capacity
  Matrix interference;  ///< I of the last Outcomes, m x capacity
  std::uint64_t next_step = 0;  ///< the step the next Gauss-Markov DrawFading must draw
  std::shared_ptr<const SuccessExpression> expression;  ///< this batch's evaluator (not shared)
};

/// The constant channel of m plants: plant i's fading h_i ~ Exp(lambda_i) (mean 1 / lambda_i),
/// independent over plants and steps, and the access point's observation noise. The batched
/// operations below write columns 0..n-1 of their outputs (episodes, with any column stride);
/// all inputs are read only in those columns; none allocates.
class Channel {
 public:
  /// fading_rate: lambda_i > 0 per plant (m >= 1 entries); the variances >= 0, per entry of the
  /// observed state and fading. Throws wcs::InputError naming the field when one is out of range.
  Channel(std::vector<double> fading_rate, double observation_state_variance,
          double observation_fading_variance);
  /// The same with the options of `model` (its per-plant vectors have m entries or none; the
  /// ranges are checked, errors name the key as channel.fading.correlation etc.). p_max bounds
  /// the powers a success expression is checked at.
  Channel(std::vector<double> fading_rate, double observation_state_variance,
          double observation_fading_variance, ChannelModel model, double p_max);

  const ChannelModel& model() const { return model_; }
  /// True for the paper's channel: DrawFading and Outcomes are the paper's laws exactly.
  bool is_paper_channel() const { return paper_; }

  /// Prepares the model state of episodes 0..n-1 of `keys` (after keys.Reset): draws the
  /// shadowing, sets a_i s_i, restarts the Gauss-Markov recursion and gives the batch its own
  /// success-expression evaluator. Nothing for the paper's channel.
  void StartEpisodes(Keys& keys, int n) const;

  int m() const { return static_cast<int>(fading_rate_.size()); }
  /// lambda_i, m entries.
  const Vector& fading_rate() const { return fading_rate_; }
  double observation_state_variance() const { return state_variance_; }
  double observation_fading_variance() const { return fading_variance_; }
  /// s_x = sqrt(state variance) and s_h = sqrt(fading variance).
  double state_noise_sd() const { return state_sd_; }
  double fading_noise_sd() const { return fading_sd_; }

  /// h(i, e) = E(i, e) / lambda_i, e < n, with E(:, e) the first m Exponential() draws of
  /// RandomStream(keys.fading[e], step). h: m x >= n.
  /// With the model options: h(i, e) = a_i s_i f(i, e), f i.i.d. as above or the Gauss-Markov
  /// recursion (whose state keys holds; step 0 starts it, every later step must follow the last).
  void DrawFading(Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> h) const;

  /// h_obs(:, e) = h(:, e) + s_h Z(:, e), Z(:, e) the first m Normal() draws of
  /// RandomStream(keys.observe_fading[e], step); h_obs = h (nothing drawn) when s_h = 0. The
  /// value is passed on as is: it can be negative. n = h.cols(); h, h_obs: m x n.
  void ObserveFading(const Keys& keys, std::uint64_t step, const Eigen::Ref<const Matrix>& h,
                     Eigen::Ref<Matrix> h_obs) const;

  /// noise(:, e) = the first noise.rows() Normal() draws of RandomStream(keys.observe_state[e],
  /// step), e < n, when s_x > 0; untouched (nothing drawn) when s_x = 0. Separate from
  /// ObserveStates so that episodes run on common random numbers can share one draw.
  void DrawStateNoise(const Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> noise) const;

  /// x_obs = x + s_x noise (noise from DrawStateNoise, read only when s_x > 0). x, noise,
  /// x_obs: nx x n, n = x.cols().
  void ObserveStates(const Eigen::Ref<const Matrix>& x, const Eigen::Ref<const Matrix>& noise,
                     Eigen::Ref<Matrix> x_obs) const;

  /// e1(:, e) = the first m Exponential() draws of RandomStream(keys.packet[e], step), e < n:
  /// the draws PacketArrives compares with h p. Taken whatever the allocation, so that policies
  /// compared on common random numbers see the same draws. e1: m x >= n.
  void DrawPacketExponentials(const Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> e1) const;

  /// success(i, e) = 1 if PacketArrives(h(i, e), p(i, e), e1(i, e)) else 0. All m x n,
  /// n = h.cols().
  static void PacketOutcomes(const Eigen::Ref<const Matrix>& h, const Eigen::Ref<const Matrix>& p,
                             const Eigen::Ref<const Matrix>& e1, Eigen::Ref<Matrix> success);

  /// success(i, e) under the model's success law (channel_model.h), with the interference
  /// I = G p (Interference) kept in keys.interference; PacketOutcomes for the paper's law.
  /// Throws wcs::NumericalError when a success expression leaves [0, 1]. All m x n.
  void Outcomes(Keys& keys, const Eigen::Ref<const Matrix>& h, const Eigen::Ref<const Matrix>& p,
                const Eigen::Ref<const Matrix>& e1, Eigen::Ref<Matrix> success) const;

 private:
  ChannelModel model_;
  bool paper_ = true, scaled_ = false;
  double p_max_ = 1.0;
  Vector rho_, innovation_sd_;  // Gauss-Markov rho_i and sqrt(1 - rho_i^2)
  Vector path_gain_;            // a_i
  void DrawModelFading(Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> h) const;
  Vector fading_rate_;
  double state_variance_ = 0.0, fading_variance_ = 0.0;
  double state_sd_ = 0.0, fading_sd_ = 0.0;
};

// Implementation: the per-step operations are inline so that a step of a small batch pays no
// call overhead (the single-episode environment step was 12% slower with them out of line).

namespace detail {

// out = a + s * b entry by entry (out = a when s = 0, b not read; b may be out): one loop over
// all entries when all three are contiguous (whole columns, the environment's buffers), else
// column by column.
inline void AddScaled(const Eigen::Ref<const Matrix>& a, double s, const Eigen::Ref<const Matrix>& b,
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

}  // namespace detail

inline void Channel::DrawFading(Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> h) const {
  if (!paper_) {
    DrawModelFading(keys, step, n, h);
    return;
  }
  const int m = this->m();
  WCS_CHECK(h.rows() == m && h.cols() >= n && n <= keys.capacity(), "DrawFading: bad sizes");
  random::Exponentials(keys.fading.data(), step, n, m, h.data(), h.outerStride());
  const double* rate = fading_rate_.data();
  for (int e = 0; e < n; ++e) {
    double* he = h.col(e).data();
    for (int i = 0; i < m; ++i) he[i] /= rate[i];
  }
}

inline void Channel::ObserveFading(const Keys& keys, std::uint64_t step, const Eigen::Ref<const Matrix>& h,
                            Eigen::Ref<Matrix> h_obs) const {
  const int m = this->m(), n = static_cast<int>(h.cols());
  WCS_CHECK(h.rows() == m && h_obs.rows() == m && h_obs.cols() == n && n <= keys.capacity(),
            "ObserveFading: bad sizes");
  const double sh = fading_sd_;
  if (sh > 0) random::Normals(keys.observe_fading.data(), step, n, m, h_obs.data(), h_obs.outerStride());
  detail::AddScaled(h, sh, h_obs, h_obs);
}

inline void Channel::DrawStateNoise(const Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> noise) const {
  WCS_CHECK(noise.cols() >= n && n <= keys.capacity(), "DrawStateNoise: bad sizes");
  if (state_sd_ > 0)
    random::Normals(keys.observe_state.data(), step, n, static_cast<int>(noise.rows()), noise.data(),
                    noise.outerStride());
}

inline void Channel::ObserveStates(const Eigen::Ref<const Matrix>& x, const Eigen::Ref<const Matrix>& noise,
                            Eigen::Ref<Matrix> x_obs) const {
  const Eigen::Index nx = x.rows(), n = x.cols();
  WCS_CHECK(x_obs.rows() == nx && x_obs.cols() == n && (state_sd_ == 0 || (noise.rows() == nx && noise.cols() == n)),
            "ObserveStates: bad sizes");
  detail::AddScaled(x, state_sd_, noise, x_obs);
}

inline void Channel::DrawPacketExponentials(const Keys& keys, std::uint64_t step, int n, Eigen::Ref<Matrix> e1) const {
  WCS_CHECK(e1.rows() == m() && e1.cols() >= n && n <= keys.capacity(), "DrawPacketExponentials: bad sizes");
  random::Exponentials(keys.packet.data(), step, n, m(), e1.data(), e1.outerStride());
}

}  // namespace wcs::channel

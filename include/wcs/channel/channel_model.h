#pragma once
// The channel model options beyond the paper's (issue 18; docs/channel-models.md): the fading
// process, large-scale gains (path loss, log-normal shadowing), the packet success law and the
// interference between plants that share the channel. The default ChannelModel is the paper's
// channel exactly: i.i.d. Exp(lambda) fading, success probability 1 - exp(-h p), no interference.
//
// With the options, the fading power of plant i at step t of an episode is
//
//   h_i,t = a_i s_i f_i,t,   a_i = max(d_i, 1)^(-alpha)            path-loss gain (distance d_i)
//                            s_i = 10^(sigma_dB z_i / 10)           shadowing, z_i ~ N(0, 1), per
//                                                                   (plant, episode)
//                            f_i,t ~ Exp(lambda_i)                  i.i.d. over t, or
//                            f_i,t = |g_i,t|^2 / lambda_i,          Gauss-Markov:
//                            g_i,0 ~ CN(0, 1),  g_i,t = rho_i g_i,t-1 + sqrt(1 - rho_i^2) e_i,t,
//                            e_i,t ~ CN(0, 1) i.i.d.
//
// so that f_i,t ~ Exp(lambda_i) at every t and corr(f_i,t, f_i,t+k) = rho_i^(2k). The packet of
// plant i arrives, given h, the powers p and the unit-exponential draw e1_i (Purpose::kPacket):
//
//   exponential     iff e1_i < h_i p_i                    (probability 1 - exp(-h_i p_i))
//   sinr-threshold  iff p_i > 0 and h_i p_i >= gamma (sigma2 + I_i)       (no draw is used)
//   expression      iff e1_i < -ln(1 - q),  q = q(h_i, p_i, I_i) in [0, 1]  (probability q)
//
// with the interference I_i = sum_{j != i} G_ij p_j (Interference()): fixed gains G, the
// interferers' fading is not part of it.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace wcs::channel {

enum class FadingModel {
  kIidExponential,  ///< f ~ Exp(lambda), independent over steps (the paper)
  kGaussMarkov,     ///< f = |g|^2 / lambda, g a first-order autoregressive CN(0, 1) process
};
enum class SuccessModel {
  kExponential,    ///< 1 - exp(-h p) (the paper)
  kSinrThreshold,  ///< h p / (sigma2 + I) >= gamma
  kExpression,     ///< a muparser expression q(h, p, interference)
};

const char* ToString(FadingModel f);
const char* ToString(SuccessModel s);

/// The options of the channel model. Per-plant vectors have m entries or none.
struct ChannelModel {
  FadingModel fading = FadingModel::kIidExponential;
  std::vector<double> correlation;  ///< rho_i in [0, 1) (Gauss-Markov only); none: 0
  double shadowing_db = 0.0;        ///< sigma_dB >= 0 of the log-normal shadowing; 0: none
  std::vector<double> distance;     ///< d_i > 0 of the path-loss gain; none: a_i = 1
  double path_loss_exponent = 2.0;  ///< alpha >= 0
  SuccessModel success = SuccessModel::kExponential;
  double threshold = 1.0;           ///< gamma > 0 (sinr-threshold)
  double noise = 1.0;               ///< sigma2 >= 0 (sinr-threshold)
  std::string expression;           ///< q(h, p, interference) (expression)
  Eigen::MatrixXd interference;     ///< G, m x m with a zero diagonal, entries >= 0; empty: none

  /// True for the paper's channel (every option at its default).
  bool IsPaperChannel() const;
  /// a_i per plant: max(d_i, 1)^(-alpha), or 1 without distances. m entries.
  std::vector<double> PathGains(int m) const;
};

/// Path-loss gain max(d, 1)^(-alpha): no gain above 1 inside the reference distance 1.
double PathLossGain(double distance, double alpha);

/// Positions of a generated layout: transmitter j uniform in [0, area]^2, its receiver at
/// distance d_j (1 without distances) in a uniform direction, from the stream
/// RandomStream(seed, Purpose::kLayout, 0, 0): per plant in order, three Uniform() draws (x, y,
/// angle / 2 pi). tx, rx: m x 2.
struct Layout {
  Eigen::MatrixXd tx, rx;
};
Layout MakeLayout(int m, double area, std::uint64_t seed, const std::vector<double>& distance);
/// G_ij = PathLossGain(|tx_j - rx_i|, alpha) for j != i, G_ii = 0.
Eigen::MatrixXd LayoutGains(const Layout& layout, double alpha);

/// I = G p: I(i, e) = sum_{j != i} G_ij p(j, e) (G's diagonal is zero). A channel assignment
/// restricts it by zeroing G_ij of plants on other channels. G: m x m; p, I: m x n.
void Interference(const Eigen::MatrixXd& G, const Eigen::Ref<const Eigen::MatrixXd>& p,
                  Eigen::Ref<Eigen::MatrixXd> I);

/// A compiled success expression q(h, p, interference) (muparser); one per thread (the
/// evaluator binds its variables). Construction checks the syntax and the names (h, p,
/// interference), and that q lies in [0, 1] on a grid of h in [0, 20], p in [0, p_max],
/// interference in [0, 10]; it throws wcs::InputError with key "channel.success.expression".
class SuccessExpression {
 public:
  SuccessExpression(const std::string& expression, double p_max);
  ~SuccessExpression();
  SuccessExpression(const SuccessExpression&) = delete;
  SuccessExpression& operator=(const SuccessExpression&) = delete;
  /// q(h, p, interference); throws wcs::NumericalError when it is not in [0, 1].
  double operator()(double h, double p, double interference) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wcs::channel

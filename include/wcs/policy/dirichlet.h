#pragma once
// The Dirichlet policy head: power allocations p = p_max * y with y ~ Dir(alpha(s)) on the simplex,
// its exact log-density and gradients, and Gamma / Dirichlet samplers on random::RandomStream.

#include <Eigen/Dense>

#include "wcs/common/random.h"
#include "wcs/policy/policy.h"

namespace wcs::policy {

/// Digamma psi(x) = d/dx log Gamma(x). For x > 0: the recurrence psi(x) = psi(x + 1) - 1/x up to
/// x >= 6, then the asymptotic series ln x - 1/(2x) - sum_{j=1..7} B_{2j} / (2j x^{2j}) (absolute
/// error below ~2e-13 for x >= 6). For x < 0 the reflection psi(x) = psi(1 - x) - pi / tan(pi x);
/// NaN at 0 and the negative integers (the poles).
double Digamma(double x);

/// log Gamma(x) for x > 0 (thread-safe: does not touch the global signgam).
double LogGamma(double x);

/// log of a Gamma(alpha, 1) draw (shape alpha > 0, scale 1): Marsaglia and Tsang (2000) for
/// alpha >= 1; for alpha < 1 the boost G(alpha) = G(alpha + 1) U^{1/alpha}, applied in log space
/// (log G = log G(alpha + 1) + log(U) / alpha) so tiny alpha does not underflow to log 0.
double SampleLogGamma(double alpha, random::RandomStream& rng);
/// A Gamma(alpha, 1) draw (mean alpha, variance alpha); exp(SampleLogGamma). May underflow to 0
/// for very small alpha.
double SampleGamma(double alpha, random::RandomStream& rng);

/// log y for y ~ Dir(alpha), alpha (k entries, > 0): y_i = G_i / sum_j G_j, G_i ~ Gamma(alpha_i, 1)
/// drawn in order i = 0..k-1 from `rng`, normalised in log space (log-sum-exp). The draw is
/// returned as log y because small alpha puts y_i below the smallest double; log y is what the
/// log-density needs. `log_y` has k entries.
void SampleLogDirichlet(const Eigen::Ref<const Vector>& alpha, random::RandomStream& rng,
                        Eigen::Ref<Vector> log_y);

/// How network outputs u (pre-activations) become concentrations alpha.
enum class AlphaLink {
  kSoftplus,  ///< alpha = softplus(u) + floor = log(1 + e^u) + floor;  dalpha/du = sigmoid(u)
  kExp,       ///< alpha = exp(u) + floor;                             dalpha/du = exp(u)
};

/// Settings of a DirichletHead.
struct DirichletOptions {
  int m = 0;           ///< number of plants (powers)
  double p_max = 0.0;  ///< power budget (W), > 0
  /// Adds one "unused power" entry (k = m + 1) whose share is dropped, so sum p <= p_max.
  bool unused_power_entry = false;
  AlphaLink link = AlphaLink::kSoftplus;
  /// Added to every alpha so it stays > 0 (and the density stays bounded away from alpha -> 0).
  double alpha_floor = 1e-3;

  /// Throws wcs::InputError naming the field that breaks its constraint.
  void Validate() const;
};

/// The Dirichlet policy (paper, Sec. III): y ~ Dir(alpha(s)) in the (k-1)-simplex, alpha = link(u)
/// with u (k x N) the network output, p = p_max * y restricted to the first m entries. Exact
/// log-density, with alpha_0 = sum_i alpha_i:
///   log Dir(y; alpha) = lgamma(alpha_0) - sum_i lgamma(alpha_i) + sum_i (alpha_i - 1) log y_i,
///   d/dalpha_i        = psi(alpha_0) - psi(alpha_i) + log y_i,
///   d/du_i            = (psi(alpha_0) - psi(alpha_i) + log y_i) * dalpha_i/du_i.
/// Samples are carried as log y (k x N). Shapes: u, alpha, log_y are k x N. Constant; no
/// parameters; does not allocate.
class DirichletHead {
 public:
  explicit DirichletHead(const DirichletOptions& options);

  const DirichletOptions& options() const { return options_; }
  int m() const { return options_.m; }
  /// Number of Dirichlet entries: m, or m + 1 with the unused-power entry.
  int k() const { return options_.m + (options_.unused_power_entry ? 1 : 0); }
  double p_max() const { return options_.p_max; }

  /// alpha = link(u) + floor, elementwise (k x N). `alpha` may alias `u`.
  void Alpha(const Eigen::Ref<const Matrix>& u, Eigen::Ref<Matrix> alpha) const;

  /// dalpha/du = link'(u), elementwise (k x N): sigmoid(u) (softplus) or exp(u) (exp).
  void LinkDerivative(const Eigen::Ref<const Matrix>& u, Eigen::Ref<Matrix> d) const;

  /// One draw per column from the single stream `rng`, columns in order (so the draws depend on
  /// how the batch is split). For per-episode reproducibility call SampleLogDirichlet per column
  /// with one stream per (seed, Purpose::kPolicy, episode, step). alpha and log_y are k x N.
  void Sample(const Eigen::Ref<const Matrix>& alpha, random::RandomStream& rng,
              Eigen::Ref<Matrix> log_y) const;

  /// p = p_max * exp(log_y), first m rows (m x N).
  void Power(const Eigen::Ref<const Matrix>& log_y, Eigen::Ref<Matrix> p) const;
  /// The mean-action allocation p = p_max * alpha / alpha_0, first m rows (m x N).
  void MeanPower(const Eigen::Ref<const Matrix>& alpha, Eigen::Ref<Matrix> p) const;

  /// log Dir(y_n; alpha_n) per column; log_prob has N entries.
  void LogProb(const Eigen::Ref<const Matrix>& log_y, const Eigen::Ref<const Matrix>& alpha,
               Eigen::Ref<Vector> log_prob) const;
  /// dS/dalpha for S = sum_n w_n log Dir(y_n; alpha_n): column n is w_n (psi(alpha_0) - psi(alpha_i)
  /// + log y_i). dalpha is k x N, overwritten.
  void LogProbGradientAlpha(const Eigen::Ref<const Matrix>& log_y, const Eigen::Ref<const Matrix>& alpha,
                            const Eigen::Ref<const Vector>& weights, Eigen::Ref<Matrix> dalpha) const;
  /// dS/du through the link (k x N, overwritten): the dL/dY to pass to Mlp::Backward.
  void LogProbGradient(const Eigen::Ref<const Matrix>& log_y, const Eigen::Ref<const Matrix>& u,
                       const Eigen::Ref<const Vector>& weights, Eigen::Ref<Matrix> du) const;

 private:
  double AlphaOf(double u) const;
  double AlphaDerivative(double u) const;

  DirichletOptions options_;
};

}  // namespace wcs::policy

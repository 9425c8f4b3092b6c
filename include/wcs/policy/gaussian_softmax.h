#pragma once
// The Gaussian-softmax policy head: Gaussian logits, mapped to a power allocation on the simplex
// by a softmax scaled by p_max.

#include <Eigen/Dense>

#include "wcs/policy/policy.h"

namespace wcs::policy {

/// Where the standard deviation of the logits comes from.
enum class LogStdMode {
  kFixed,          ///< one scalar std set (and scheduled) by the learner; not learned
  kSharedLearned,  ///< a learnable log-std per logit (k entries), the same for every sample
  kPerSample,      ///< the network outputs [mu; log_std] (2k rows), one log-std per sample
};

/// Settings of a GaussianSoftmaxHead.
struct GaussianSoftmaxOptions {
  int m = 0;           ///< number of plants (powers)
  double p_max = 0.0;  ///< power budget (W), > 0
  /// Adds one "unused power" logit (k = m + 1) whose share is dropped, so sum p <= p_max; without
  /// it k = m and sum p = p_max exactly.
  bool unused_power_logit = false;
  LogStdMode log_std_mode = LogStdMode::kSharedLearned;
  double log_std_min = -5.0;  ///< lower clamp of log sigma
  double log_std_max = 2.0;   ///< upper clamp of log sigma, > log_std_min

  /// Throws wcs::InputError naming the field that breaks its constraint.
  void Validate() const;
};

/// The Gaussian-softmax policy of the paper (Sec. III): logits a ~ N(mu, diag(sigma^2)) in R^k,
/// power p = p_max * softmax(a) restricted to the first m entries:
///   p_i = p_max exp(a_i) / sum_{j=1..k} exp(a_j),  i = 1..m,
/// so p >= 0 and sum p = p_max (k = m) or sum p <= p_max (k = m + 1, the last entry is unused).
///
/// The REINFORCE log-probability is that of the Gaussian sample a before the softmax:
///   log pi(a | mu, s) = sum_{i=1..k} [ -(a_i - mu_i)^2 / (2 sigma_i^2) - log sigma_i - log(2 pi)/2 ],
///   sigma_i = exp(clamp(s_i, log_std_min, log_std_max)).
/// Gradients:  d log pi / d mu_i = (a_i - mu_i) / sigma_i^2,
///             d log pi / d s_i  = ((a_i - mu_i) / sigma_i)^2 - 1  if log_std_min <= s_i <= log_std_max,
///                                 0                                 otherwise.
/// Clamp convention: the derivative w.r.t. the unclamped parameter s is zero strictly outside the
/// interval (the function is flat there) and is the inside derivative on the closed interval,
/// boundary included (the one-sided derivative from inside). So a learner that projects s back
/// into [log_std_min, log_std_max] after each step (ClampLogStd) never gets stuck at the bound.
///
/// Shapes: mu, a, z are k x N (one column per sample). A log-std argument `log_std` is either
/// k x 1 (shared by all columns, kFixed / kSharedLearned) or k x N (kPerSample). The head is a
/// constant description; it holds no parameters and does not allocate.
class GaussianSoftmaxHead {
 public:
  explicit GaussianSoftmaxHead(const GaussianSoftmaxOptions& options);

  const GaussianSoftmaxOptions& options() const { return options_; }
  int m() const { return options_.m; }
  /// Number of logits: m, or m + 1 with the unused-power logit.
  int k() const { return options_.m + (options_.unused_power_logit ? 1 : 0); }
  double p_max() const { return options_.p_max; }
  /// Rows the network must output: k (mu only) or 2k ([mu; log_std], kPerSample).
  int network_outputs() const { return options_.log_std_mode == LogStdMode::kPerSample ? 2 * k() : k(); }

  /// clamp(s, log_std_min, log_std_max).
  double ClampLogStd(double s) const;
  /// 1 if the gradient w.r.t. s passes (log_std_min <= s <= log_std_max), else 0.
  double ClampPass(double s) const;

  /// a = mu + sigma .* z, z standard normal (k x N, supplied by the caller, e.g. from a
  /// random::RandomStream with Purpose::kPolicy). `a` may alias `z` or `mu`.
  void Sample(const Eigen::Ref<const Matrix>& mu, const Eigen::Ref<const Matrix>& log_std,
              const Eigen::Ref<const Matrix>& z, Eigen::Ref<Matrix> a) const;

  /// p = p_max * softmax(logits), first m of the k entries; logits k x N, p m x N. Stable for any
  /// finite logits (the column maximum is subtracted before exponentiation).
  void Power(const Eigen::Ref<const Matrix>& logits, Eigen::Ref<Matrix> p) const;
  /// The mean-action allocation used for evaluation, p = p_max * softmax(mu) (deterministic).
  void MeanPower(const Eigen::Ref<const Matrix>& mu, Eigen::Ref<Matrix> p) const { Power(mu, p); }

  /// log pi(a_n | mu_n, s) per column n; log_prob has N entries.
  void LogProb(const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const Matrix>& mu,
               const Eigen::Ref<const Matrix>& log_std, Eigen::Ref<Vector> log_prob) const;

  /// Gradients of the weighted sum S = sum_n w_n log pi(a_n | mu_n, s) (e.g. w_n the advantage of
  /// sample n): dmu = dS/dmu (k x N; column n is w_n d log pi_n / d mu_n, ready to be passed to
  /// Mlp::Backward as dL/dY) and dlog_std = dS/ds with the shape of log_std (k x 1: summed over
  /// the columns; k x N: per column). Both are overwritten. weights has N entries.
  void LogProbGradient(const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const Matrix>& mu,
                       const Eigen::Ref<const Matrix>& log_std, const Eigen::Ref<const Vector>& weights,
                       Eigen::Ref<Matrix> dmu, Eigen::Ref<Matrix> dlog_std) const;

  /// Differential entropy of the logit Gaussian, sum_i (log sigma_i + (1 + log 2 pi) / 2), per
  /// column of log_std (1 entry for a shared log-std, N for per-sample).
  Vector Entropy(const Eigen::Ref<const Matrix>& log_std) const;

 private:
  void CheckLogStd(const Eigen::Ref<const Matrix>& log_std, Eigen::Index N) const;

  GaussianSoftmaxOptions options_;
};

/// out = scale * softmax(logits) per column, keeping the first out.rows() of the logits.rows()
/// entries (the rest still count in the normaliser). logits k x N, out r x N with r <= k. The
/// column maximum is subtracted first, so any finite logits are safe; throws wcs::NumericalError
/// naming the column when a column holds NaN or +inf (or only -inf).
void ScaledSoftmax(const Eigen::Ref<const Matrix>& logits, double scale, Eigen::Ref<Matrix> out);

}  // namespace wcs::policy

#pragma once
// The scheduling head of the learned policy for N = channel.channels < m orthogonal channels: a
// Plackett-Luce choice of N plants (Gumbel top-N of the network's scores) and a Gaussian-softmax
// power split among the chosen plants, with its exact log-probability (docs/scheduling.md).

#include <Eigen/Dense>

#include "wcs/policy/policy.h"

namespace wcs::policy {

using IndexMatrix = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic>;

/// The action of one sample is (c, a_c): an ordered choice c = (c_1, ..., c_N) of N distinct plants
/// and Gaussian logits a_{c_k} of the chosen plants, both from the same network output mu (m
/// scores):
///   c ~ Plackett-Luce(mu):  P(c | mu) = prod_{k=1..N} exp(mu_{c_k}) / sum_{j not in {c_1..c_{k-1}}} exp(mu_j),
///   a_{c_k} ~ N(mu_{c_k}, sigma^2) independently,
///   p_{c_k} = p_max exp(a_{c_k}) / sum_{l=1..N} exp(a_{c_l}),   p_i = 0 for the m - N other plants.
/// So exactly N plants get power and sum p = p_max. c is drawn as the Gumbel top-N: with
/// E_i ~ Exp(1), c lists the N largest mu_i - ln E_i in decreasing order, whose law is
/// Plackett-Luce(mu) (the exponential race: E_i / e^{mu_i} are independent Exp(e^{mu_i})).
///
/// log pi(c, a | mu) = sum_k [mu_{c_k} - ln sum_{j in R_k} exp(mu_j)]
///                   + sum_k [-(a_{c_k} - mu_{c_k})^2 / (2 sigma^2) - ln sigma - ln(2 pi) / 2],
/// R_k = the plants not in {c_1..c_{k-1}}, and its gradient
///   d log pi / d mu_j = sum_k [1{j = c_k} - 1{j in R_k} softmax_{R_k}(mu)_j] + 1{j in c} (a_j - mu_j) / sigma^2.
/// The logits a of plants not chosen are not part of the action and do not enter.
///
/// The mean action for evaluation: the N plants of the largest mu (ties to the lower index),
/// p = p_max softmax(mu) over them. Shapes: mu, a, E are m x n (one column per sample), c is N x n.
class SchedulingHead {
 public:
  /// m plants, N = channels (1 <= N <= m) transmit, power budget p_max > 0.
  SchedulingHead(int m, int channels, double p_max);

  int m() const { return m_; }
  int channels() const { return n_; }
  double p_max() const { return p_max_; }

  /// c (N x n): the Gumbel top-N of mu with the unit exponentials E (m x n, e.g. from a
  /// random::RandomStream with Purpose::kPolicy): per column the N largest mu_i - ln E_i, largest
  /// first (ties to the lower index).
  void Choose(const Eigen::Ref<const Matrix>& mu, const Eigen::Ref<const Matrix>& E, Eigen::Ref<IndexMatrix> c) const;
  /// p (m x n): p_max softmax(a) over the chosen plants of each column, 0 for the others.
  void Power(const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const IndexMatrix>& c, Eigen::Ref<Matrix> p) const;
  /// The deterministic evaluation action: top-N of mu, p = p_max softmax(mu) over them.
  void MeanPower(const Eigen::Ref<const Matrix>& mu, Eigen::Ref<Matrix> p) const;

  /// ln P(c | mu) of one ordered choice: the Plackett-Luce term alone (mu m entries, c N entries).
  static double ChoiceLogProb(const double* mu, int m, const int* c, int N);
  /// log pi(c_n, a_n | mu_n) per column (log_prob n entries), sigma > 0 the std of the logits.
  void LogProb(const Eigen::Ref<const IndexMatrix>& c, const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const Matrix>& mu,
               double sigma, Eigen::Ref<Vector> log_prob) const;
  /// dmu = d/dmu of S = sum_n w_n log pi(c_n, a_n | mu_n) (m x n, overwritten; column n is w_n
  /// d log pi_n / d mu_n, ready for LearnedPolicy::BackwardLogits). weights has n entries.
  void LogProbGradient(const Eigen::Ref<const IndexMatrix>& c, const Eigen::Ref<const Matrix>& a,
                       const Eigen::Ref<const Matrix>& mu, double sigma, const Eigen::Ref<const Vector>& weights,
                       Eigen::Ref<Matrix> dmu) const;

 private:
  void CheckChoice(const Eigen::Ref<const IndexMatrix>& c, Eigen::Index n) const;
  int m_, n_;
  double p_max_;
};

}  // namespace wcs::policy

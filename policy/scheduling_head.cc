#include "wcs/policy/scheduling_head.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "wcs/common/check.h"
#include "wcs/policy/scheduling_baselines.h"

namespace wcs::policy {

namespace {

constexpr double kHalfLog2Pi = 0.91893853320467274178;  // ln(2 pi) / 2

// p_max softmax over the entries idx[0..N) of column `col` of v, into column `col` of p (zeroed).
void SoftmaxOver(const Eigen::Ref<const Matrix>& v, Eigen::Index col, const int* idx, int N, double p_max,
                 Eigen::Ref<Matrix> p) {
  double top = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < N; ++k) top = std::max(top, v(idx[k], col));
  WCS_CHECK(std::isfinite(top), "scheduling head: non-finite logits in column " << col);
  double z = 0.0;
  for (int k = 0; k < N; ++k) z += std::exp(v(idx[k], col) - top);
  p.col(col).setZero();
  for (int k = 0; k < N; ++k) p(idx[k], col) = p_max * std::exp(v(idx[k], col) - top) / z;
}

}  // namespace

SchedulingHead::SchedulingHead(int m, int channels, double p_max) : m_(m), n_(channels), p_max_(p_max) {
  WCS_CHECK(m >= 1 && channels >= 1 && channels <= m, "scheduling head: expected 1 <= channels <= m, got " << channels << " and m = " << m);
  WCS_CHECK(p_max > 0, "scheduling head: p_max must be > 0");
}

void SchedulingHead::CheckChoice(const Eigen::Ref<const IndexMatrix>& c, Eigen::Index n) const {
  WCS_CHECK(c.rows() == n_ && c.cols() == n, "scheduling head: choice must be " << n_ << " x " << n);
}

void SchedulingHead::Choose(const Eigen::Ref<const Matrix>& mu, const Eigen::Ref<const Matrix>& E,
                            Eigen::Ref<IndexMatrix> c) const {
  const Eigen::Index n = mu.cols();
  WCS_CHECK(mu.rows() == m_ && E.rows() == m_ && E.cols() == n, "scheduling head: Choose shapes");
  CheckChoice(c, n);
  std::vector<double> key(m_);
  std::vector<int> order(m_);
  for (Eigen::Index e = 0; e < n; ++e) {
    for (int i = 0; i < m_; ++i) key[i] = mu(i, e) - std::log(E(i, e));
    std::iota(order.begin(), order.end(), 0);
    auto k = [&](int i) { return std::isnan(key[i]) ? -std::numeric_limits<double>::infinity() : key[i]; };
    std::partial_sort(order.begin(), order.begin() + n_, order.end(),
                      [&](int a, int b) { return k(a) > k(b) || (k(a) == k(b) && a < b); });
    for (int j = 0; j < n_; ++j) c(j, e) = order[j];
  }
}

void SchedulingHead::Power(const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const IndexMatrix>& c,
                           Eigen::Ref<Matrix> p) const {
  const Eigen::Index n = a.cols();
  WCS_CHECK(a.rows() == m_ && p.rows() == m_ && p.cols() == n, "scheduling head: Power shapes");
  CheckChoice(c, n);
  for (Eigen::Index e = 0; e < n; ++e) SoftmaxOver(a, e, c.col(e).data(), n_, p_max_, p);
}

void SchedulingHead::MeanPower(const Eigen::Ref<const Matrix>& mu, Eigen::Ref<Matrix> p) const {
  const Eigen::Index n = mu.cols();
  WCS_CHECK(mu.rows() == m_ && p.rows() == m_ && p.cols() == n, "scheduling head: MeanPower shapes");
  std::vector<double> s(m_);
  std::vector<int> order(m_), chosen(n_);
  for (Eigen::Index e = 0; e < n; ++e) {
    for (int i = 0; i < m_; ++i) s[i] = mu(i, e);
    TopN(s.data(), m_, n_, order.data(), chosen.data());
    SoftmaxOver(mu, e, chosen.data(), n_, p_max_, p);
  }
}

double SchedulingHead::ChoiceLogProb(const double* mu, int m, const int* c, int N) {
  std::vector<unsigned char> taken(m, 0);
  double top = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) top = std::max(top, mu[i]);
  double lp = 0.0;
  for (int k = 0; k < N; ++k) {
    double z = 0.0;
    for (int j = 0; j < m; ++j)
      if (!taken[j]) z += std::exp(mu[j] - top);
    lp += mu[c[k]] - top - std::log(z);
    taken[c[k]] = 1;
  }
  return lp;
}

void SchedulingHead::LogProb(const Eigen::Ref<const IndexMatrix>& c, const Eigen::Ref<const Matrix>& a,
                             const Eigen::Ref<const Matrix>& mu, double sigma, Eigen::Ref<Vector> log_prob) const {
  const Eigen::Index n = mu.cols();
  WCS_CHECK(mu.rows() == m_ && a.rows() == m_ && a.cols() == n && log_prob.size() == n && sigma > 0,
            "scheduling head: LogProb shapes");
  CheckChoice(c, n);
  std::vector<double> col(m_);
  for (Eigen::Index e = 0; e < n; ++e) {
    for (int i = 0; i < m_; ++i) col[i] = mu(i, e);
    double lp = ChoiceLogProb(col.data(), m_, c.col(e).data(), n_);
    for (int k = 0; k < n_; ++k) {
      const double r = (a(c(k, e), e) - mu(c(k, e), e)) / sigma;
      lp += -0.5 * r * r - std::log(sigma) - kHalfLog2Pi;
    }
    log_prob[e] = lp;
  }
}

void SchedulingHead::LogProbGradient(const Eigen::Ref<const IndexMatrix>& c, const Eigen::Ref<const Matrix>& a,
                                     const Eigen::Ref<const Matrix>& mu, double sigma,
                                     const Eigen::Ref<const Vector>& weights, Eigen::Ref<Matrix> dmu) const {
  const Eigen::Index n = mu.cols();
  WCS_CHECK(mu.rows() == m_ && a.rows() == m_ && a.cols() == n && weights.size() == n && dmu.rows() == m_ &&
                dmu.cols() == n && sigma > 0,
            "scheduling head: LogProbGradient shapes");
  CheckChoice(c, n);
  std::vector<unsigned char> taken(m_);
  std::vector<double> ex(m_);
  const double inv_var = 1.0 / (sigma * sigma);
  for (Eigen::Index e = 0; e < n; ++e) {
    auto g = dmu.col(e);
    g.setZero();
    const double w = weights[e];
    if (w == 0.0) continue;
    const double top = mu.col(e).maxCoeff();
    for (int i = 0; i < m_; ++i) ex[i] = std::exp(mu(i, e) - top);
    std::fill(taken.begin(), taken.end(), 0);
    for (int k = 0; k < n_; ++k) {
      double z = 0.0;
      for (int j = 0; j < m_; ++j)
        if (!taken[j]) z += ex[j];
      for (int j = 0; j < m_; ++j)
        if (!taken[j]) g[j] -= ex[j] / z;
      const int ck = c(k, e);
      g[ck] += 1.0 + (a(ck, e) - mu(ck, e)) * inv_var;
      taken[ck] = 1;
    }
    g *= w;
  }
}

}  // namespace wcs::policy

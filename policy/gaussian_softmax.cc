#include "wcs/policy/gaussian_softmax.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "wcs/common/check.h"

namespace wcs::policy {

using Eigen::Index;

// Heads with at most this many logits and one shared log-std take one exp per row.
constexpr Index kMaxHoisted = 256;

namespace {
constexpr double kHalfLog2Pi = 0.91893853320467274178032973640562;  // log(2 pi) / 2
}  // namespace

void GaussianSoftmaxOptions::Validate() const {
  WCS_REQUIRE(m > 0, "gaussian-softmax policy: m must be > 0, got " << m);
  WCS_REQUIRE(p_max > 0.0 && std::isfinite(p_max),
              "gaussian-softmax policy: p_max must be finite and > 0, got " << p_max);
  WCS_REQUIRE(std::isfinite(log_std_min) && std::isfinite(log_std_max) && log_std_min < log_std_max,
              "gaussian-softmax policy: need finite log_std_min < log_std_max, got " << log_std_min << " and "
                                                                                     << log_std_max);
}

GaussianSoftmaxHead::GaussianSoftmaxHead(const GaussianSoftmaxOptions& options) : options_(options) {
  options_.Validate();
}

double GaussianSoftmaxHead::ClampLogStd(double s) const {
  return std::clamp(s, options_.log_std_min, options_.log_std_max);
}

double GaussianSoftmaxHead::ClampPass(double s) const {
  return (s >= options_.log_std_min && s <= options_.log_std_max) ? 1.0 : 0.0;
}

void GaussianSoftmaxHead::CheckLogStd(const Eigen::Ref<const Matrix>& log_std, Index N) const {
  WCS_CHECK(log_std.rows() == k() && (log_std.cols() == 1 || log_std.cols() == N),
            "log-std: expected " << k() << " x 1 or " << k() << " x " << N << ", got " << log_std.rows()
                                 << " x " << log_std.cols());
}

void GaussianSoftmaxHead::Sample(const Eigen::Ref<const Matrix>& mu, const Eigen::Ref<const Matrix>& log_std,
                                 const Eigen::Ref<const Matrix>& z, Eigen::Ref<Matrix> a) const {
  const Index K = k(), N = mu.cols();
  WCS_CHECK(mu.rows() == K, "mu: expected " << K << " rows, got " << mu.rows());
  WCS_CHECK(z.rows() == K && z.cols() == N && a.rows() == K && a.cols() == N,
            "z and a: expected " << K << " x " << N);
  CheckLogStd(log_std, N);
  if (log_std.cols() == 1 && K <= kMaxHoisted) {  // one exp per row, not per sample (same values)
    double sigma[kMaxHoisted];
    for (Index i = 0; i < K; ++i) sigma[i] = std::exp(ClampLogStd(log_std(i, 0)));
    for (Index n = 0; n < N; ++n)
      for (Index i = 0; i < K; ++i) a(i, n) = mu(i, n) + sigma[i] * z(i, n);
    return;
  }
  const bool shared = log_std.cols() == 1;
  for (Index n = 0; n < N; ++n) {
    const Index c = shared ? 0 : n;
    for (Index i = 0; i < K; ++i) a(i, n) = mu(i, n) + std::exp(ClampLogStd(log_std(i, c))) * z(i, n);
  }
}

void ScaledSoftmax(const Eigen::Ref<const Matrix>& logits, double scale, Eigen::Ref<Matrix> out) {
  const Index K = logits.rows(), R = out.rows(), N = logits.cols();
  WCS_CHECK(K > 0 && R <= K && out.cols() == N,
            "softmax: logits " << K << " x " << N << " into " << R << " x " << out.cols());
  // exp(logits - column max) for the whole block at once, in place in `out`: Eigen's
  // vectorised exp over contiguous columns (a scalar libm call per entry was 8% of a training
  // iteration). Rows past R (the unused-power logit) are summed with a scalar exp.
  for (Index n = 0; n < N; ++n) {
    const double top = logits.col(n).maxCoeff();
    if (!std::isfinite(top)) {
      throw NumericalError("softmax: column " + std::to_string(n) + " of the logits is not finite");
    }
    out.col(n) = logits.col(n).head(R).array() - top;  // <= 0, and the maximum gives exactly 0
  }
  if (out.outerStride() == R) {
    // Contiguous: one linear pass, so every entry but the block's last few takes Eigen's vector
    // exp (per column, 2 of the paper's 10 entries fell to a libm call: 4% of an iteration).
    Eigen::Map<Eigen::ArrayXd> flat(out.data(), R * N);
    flat = flat.exp();
  } else {
    out.array() = out.array().exp();
  }
  for (Index n = 0; n < N; ++n) {
    double total = out.col(n).sum();
    if (R < K) {
      const double top = logits.col(n).maxCoeff();
      for (Index i = R; i < K; ++i) total += std::exp(logits(i, n) - top);
    }
    if (!std::isfinite(total)) {
      throw NumericalError("softmax: column " + std::to_string(n) + " of the logits is not finite");
    }
    out.col(n) *= scale / total;
  }
}

void GaussianSoftmaxHead::Power(const Eigen::Ref<const Matrix>& logits, Eigen::Ref<Matrix> p) const {
  WCS_CHECK(logits.rows() == k(), "logits: expected " << k() << " rows, got " << logits.rows());
  WCS_CHECK(p.rows() == m() && p.cols() == logits.cols(),
            "power: expected " << m() << " x " << logits.cols() << ", got " << p.rows() << " x " << p.cols());
  ScaledSoftmax(logits, options_.p_max, p);
}

void GaussianSoftmaxHead::LogProb(const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const Matrix>& mu,
                                  const Eigen::Ref<const Matrix>& log_std,
                                  Eigen::Ref<Vector> log_prob) const {
  const Index K = k(), N = mu.cols();
  WCS_CHECK(mu.rows() == K && a.rows() == K && a.cols() == N && log_prob.size() == N,
            "log-prob: expected a and mu of " << K << " x " << N << " and " << N << " outputs");
  CheckLogStd(log_std, N);
  const bool shared = log_std.cols() == 1;
  for (Index n = 0; n < N; ++n) {
    const Index c = shared ? 0 : n;
    double total = 0.0;
    for (Index i = 0; i < K; ++i) {
      const double s = ClampLogStd(log_std(i, c));
      const double u = (a(i, n) - mu(i, n)) * std::exp(-s);
      total += -0.5 * u * u - s - kHalfLog2Pi;
    }
    log_prob[n] = total;
  }
}

void GaussianSoftmaxHead::LogProbGradient(const Eigen::Ref<const Matrix>& a,
                                          const Eigen::Ref<const Matrix>& mu,
                                          const Eigen::Ref<const Matrix>& log_std,
                                          const Eigen::Ref<const Vector>& weights, Eigen::Ref<Matrix> dmu,
                                          Eigen::Ref<Matrix> dlog_std) const {
  const Index K = k(), N = mu.cols();
  WCS_CHECK(mu.rows() == K && a.rows() == K && a.cols() == N && weights.size() == N,
            "log-prob gradient: expected a and mu of " << K << " x " << N << " and " << N << " weights");
  WCS_CHECK(dmu.rows() == K && dmu.cols() == N, "dmu: expected " << K << " x " << N);
  CheckLogStd(log_std, N);
  WCS_CHECK(dlog_std.rows() == K && dlog_std.cols() == log_std.cols(),
            "dlog_std: expected the shape of log_std, " << K << " x " << log_std.cols());
  const bool shared = log_std.cols() == 1;
  dlog_std.setZero();
  if (shared && K <= kMaxHoisted) {  // one exp per row, not per sample (the same values)
    double inv_sigma[kMaxHoisted], pass[kMaxHoisted];
    for (Index i = 0; i < K; ++i) {
      inv_sigma[i] = std::exp(-ClampLogStd(log_std(i, 0)));
      pass[i] = ClampPass(log_std(i, 0));
    }
    for (Index n = 0; n < N; ++n) {
      const double w = weights[n];
      for (Index i = 0; i < K; ++i) {
        const double u = (a(i, n) - mu(i, n)) * inv_sigma[i];  // the standardised sample
        dmu(i, n) = w * u * inv_sigma[i];
        dlog_std(i, 0) += w * (u * u - 1.0) * pass[i];
      }
    }
    return;
  }
  for (Index n = 0; n < N; ++n) {
    const Index c = shared ? 0 : n;
    const double w = weights[n];
    for (Index i = 0; i < K; ++i) {
      const double raw = log_std(i, c);
      const double inv_sigma = std::exp(-ClampLogStd(raw));
      const double u = (a(i, n) - mu(i, n)) * inv_sigma;  // the standardised sample
      dmu(i, n) = w * u * inv_sigma;
      dlog_std(i, c) += w * (u * u - 1.0) * ClampPass(raw);
    }
  }
}

Vector GaussianSoftmaxHead::Entropy(const Eigen::Ref<const Matrix>& log_std) const {
  WCS_CHECK(log_std.rows() == k(), "log-std: expected " << k() << " rows, got " << log_std.rows());
  Vector h(log_std.cols());
  for (Index c = 0; c < log_std.cols(); ++c) {
    double total = 0.0;
    for (Index i = 0; i < k(); ++i) total += ClampLogStd(log_std(i, c)) + 0.5 + kHalfLog2Pi;
    h[c] = total;
  }
  return h;
}

}  // namespace wcs::policy

#include "wcs/policy/dirichlet.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "wcs/common/check.h"

namespace wcs::policy {

using Eigen::Index;

namespace {
constexpr double kPi = 3.14159265358979323846264338327950288;
}  // namespace

double Digamma(double x) {
  if (std::isnan(x)) return x;
  if (x <= 0.0) {
    if (x == std::floor(x)) return std::numeric_limits<double>::quiet_NaN();  // pole
    // Reflection: psi(1 - x) - psi(x) = pi cot(pi x).
    return Digamma(1.0 - x) - kPi / std::tan(kPi * x);
  }
  double result = 0.0;
  while (x < 6.0) {
    result -= 1.0 / x;
    x += 1.0;
  }
  const double r = 1.0 / x;
  const double r2 = r * r;
  // -sum_{j=1..7} B_2j / (2j x^2j) in Horner form over r2 = 1/x^2.
  const double series =
      r2 * (-1.0 / 12 +
            r2 * (1.0 / 120 +
                  r2 * (-1.0 / 252 +
                        r2 * (1.0 / 240 + r2 * (-1.0 / 132 + r2 * (691.0 / 32760 + r2 * (-1.0 / 12)))))));
  return result + std::log(x) - 0.5 * r + series;
}

double LogGamma(double x) {
#if defined(__GLIBC__) || defined(__APPLE__)
  int sign = 0;
  return lgamma_r(x, &sign);
#else
  return std::lgamma(x);
#endif
}

double SampleLogGamma(double alpha, random::RandomStream& rng) {
  WCS_CHECK(alpha > 0.0 && std::isfinite(alpha), "Gamma shape must be finite and > 0, got " << alpha);
  if (alpha < 1.0) {
    // G(alpha) = G(alpha + 1) * U^(1 / alpha) (Marsaglia and Tsang, 2000, Sec. 6).
    const double log_u = std::log(rng.Uniform());
    return SampleLogGamma(alpha + 1.0, rng) + log_u / alpha;
  }
  const double d = alpha - 1.0 / 3.0;
  const double c = 1.0 / std::sqrt(9.0 * d);
  for (;;) {
    double z, v;
    do {
      z = rng.Normal();
      v = 1.0 + c * z;
    } while (v <= 0.0);
    v = v * v * v;
    const double u = rng.Uniform();
    const double z2 = z * z;
    if (u < 1.0 - 0.0331 * z2 * z2 || std::log(u) < 0.5 * z2 + d * (1.0 - v + std::log(v))) {
      return std::log(d) + std::log(v);
    }
  }
}

double SampleGamma(double alpha, random::RandomStream& rng) { return std::exp(SampleLogGamma(alpha, rng)); }

void SampleLogDirichlet(const Eigen::Ref<const Vector>& alpha, random::RandomStream& rng,
                        Eigen::Ref<Vector> log_y) {
  const Index K = alpha.size();
  WCS_CHECK(K > 0 && log_y.size() == K,
            "Dirichlet sample: expected " << K << " entries, got " << log_y.size());
  double top = -std::numeric_limits<double>::infinity();
  for (Index i = 0; i < K; ++i) {
    log_y[i] = SampleLogGamma(alpha[i], rng);
    top = std::max(top, log_y[i]);
  }
  double total = 0.0;
  for (Index i = 0; i < K; ++i) total += std::exp(log_y[i] - top);
  log_y.array() -= top + std::log(total);
}

void DirichletOptions::Validate() const {
  WCS_REQUIRE(m > 0, "dirichlet policy: m must be > 0, got " << m);
  WCS_REQUIRE(m + (unused_power_entry ? 1 : 0) >= 2,
              "dirichlet policy: needs at least 2 entries (m >= 2 or unused_power_entry), got m = " << m);
  WCS_REQUIRE(p_max > 0.0 && std::isfinite(p_max),
              "dirichlet policy: p_max must be finite and > 0, got " << p_max);
  WCS_REQUIRE(alpha_floor >= 0.0 && std::isfinite(alpha_floor),
              "dirichlet policy: alpha_floor must be finite and >= 0, got " << alpha_floor);
}

DirichletHead::DirichletHead(const DirichletOptions& options) : options_(options) { options_.Validate(); }

double DirichletHead::AlphaOf(double u) const {
  if (options_.link == AlphaLink::kExp) return std::exp(u) + options_.alpha_floor;
  // softplus(u) = max(u, 0) + log1p(exp(-|u|)), stable for any u.
  return std::max(u, 0.0) + std::log1p(std::exp(-std::abs(u))) + options_.alpha_floor;
}

double DirichletHead::AlphaDerivative(double u) const {
  if (options_.link == AlphaLink::kExp) return std::exp(u);
  // sigmoid(u), stable for any u.
  if (u >= 0.0) return 1.0 / (1.0 + std::exp(-u));
  const double e = std::exp(u);
  return e / (1.0 + e);
}

void DirichletHead::Alpha(const Eigen::Ref<const Matrix>& u, Eigen::Ref<Matrix> alpha) const {
  WCS_CHECK(u.rows() == k() && alpha.rows() == k() && alpha.cols() == u.cols(),
            "alpha: expected " << k() << " x " << u.cols());
  for (Index n = 0; n < u.cols(); ++n) {
    for (Index i = 0; i < k(); ++i) alpha(i, n) = AlphaOf(u(i, n));
  }
}

void DirichletHead::LinkDerivative(const Eigen::Ref<const Matrix>& u, Eigen::Ref<Matrix> d) const {
  WCS_CHECK(u.rows() == k() && d.rows() == k() && d.cols() == u.cols(),
            "link derivative: expected " << k() << " x " << u.cols());
  for (Index n = 0; n < u.cols(); ++n) {
    for (Index i = 0; i < k(); ++i) d(i, n) = AlphaDerivative(u(i, n));
  }
}

void DirichletHead::Sample(const Eigen::Ref<const Matrix>& alpha, random::RandomStream& rng,
                           Eigen::Ref<Matrix> log_y) const {
  WCS_CHECK(alpha.rows() == k() && log_y.rows() == k() && log_y.cols() == alpha.cols(),
            "Dirichlet sample: expected " << k() << " x " << alpha.cols());
  for (Index n = 0; n < alpha.cols(); ++n) SampleLogDirichlet(alpha.col(n), rng, log_y.col(n));
}

void DirichletHead::Power(const Eigen::Ref<const Matrix>& log_y, Eigen::Ref<Matrix> p) const {
  WCS_CHECK(log_y.rows() == k() && p.rows() == m() && p.cols() == log_y.cols(),
            "power: expected log_y " << k() << " x N into " << m() << " x N");
  p = options_.p_max * log_y.topRows(m()).array().exp().matrix();
}

void DirichletHead::MeanPower(const Eigen::Ref<const Matrix>& alpha, Eigen::Ref<Matrix> p) const {
  WCS_CHECK(alpha.rows() == k() && p.rows() == m() && p.cols() == alpha.cols(),
            "mean power: expected alpha " << k() << " x N into " << m() << " x N");
  for (Index n = 0; n < alpha.cols(); ++n) {
    p.col(n) = (options_.p_max / alpha.col(n).sum()) * alpha.col(n).head(m());
  }
}

void DirichletHead::LogProb(const Eigen::Ref<const Matrix>& log_y, const Eigen::Ref<const Matrix>& alpha,
                            Eigen::Ref<Vector> log_prob) const {
  const Index K = k(), N = alpha.cols();
  WCS_CHECK(alpha.rows() == K && log_y.rows() == K && log_y.cols() == N && log_prob.size() == N,
            "Dirichlet log-prob: expected log_y and alpha of " << K << " x " << N);
  for (Index n = 0; n < N; ++n) {
    double alpha0 = 0.0, total = 0.0;
    for (Index i = 0; i < K; ++i) {
      const double a = alpha(i, n);
      alpha0 += a;
      total += (a - 1.0) * log_y(i, n) - LogGamma(a);
    }
    log_prob[n] = total + LogGamma(alpha0);
  }
}

void DirichletHead::LogProbGradientAlpha(const Eigen::Ref<const Matrix>& log_y,
                                         const Eigen::Ref<const Matrix>& alpha,
                                         const Eigen::Ref<const Vector>& weights,
                                         Eigen::Ref<Matrix> dalpha) const {
  const Index K = k(), N = alpha.cols();
  WCS_CHECK(alpha.rows() == K && log_y.rows() == K && log_y.cols() == N && weights.size() == N &&
                dalpha.rows() == K && dalpha.cols() == N,
            "Dirichlet gradient: expected log_y, alpha, dalpha of " << K << " x " << N << " and " << N
                                                                    << " weights");
  for (Index n = 0; n < N; ++n) {
    const double psi0 = Digamma(alpha.col(n).sum());
    for (Index i = 0; i < K; ++i) dalpha(i, n) = weights[n] * (psi0 - Digamma(alpha(i, n)) + log_y(i, n));
  }
}

void DirichletHead::LogProbGradient(const Eigen::Ref<const Matrix>& log_y, const Eigen::Ref<const Matrix>& u,
                                    const Eigen::Ref<const Vector>& weights, Eigen::Ref<Matrix> du) const {
  const Index K = k(), N = u.cols();
  WCS_CHECK(u.rows() == K && log_y.rows() == K && log_y.cols() == N && weights.size() == N &&
                du.rows() == K && du.cols() == N,
            "Dirichlet gradient: expected log_y, u, du of " << K << " x " << N << " and " << N << " weights");
  for (Index n = 0; n < N; ++n) {
    double alpha0 = 0.0;
    for (Index i = 0; i < K; ++i) alpha0 += AlphaOf(u(i, n));
    const double psi0 = Digamma(alpha0);
    for (Index i = 0; i < K; ++i) {
      du(i, n) = weights[n] * (psi0 - Digamma(AlphaOf(u(i, n))) + log_y(i, n)) * AlphaDerivative(u(i, n));
    }
  }
}

}  // namespace wcs::policy

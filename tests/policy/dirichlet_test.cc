#include "wcs/policy/dirichlet.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::policy {
namespace {

using Eigen::Index;
using wcs::testing::RelativeError;

constexpr double kPi = 3.14159265358979323846;

DirichletHead MakeHead(int m, double p_max, bool extra, AlphaLink link = AlphaLink::kSoftplus) {
  DirichletOptions o;
  o.m = m;
  o.p_max = p_max;
  o.unused_power_entry = extra;
  o.link = link;
  return DirichletHead(o);
}

Matrix RandomMatrix(Index rows, Index cols, std::uint64_t tag, double scale = 1.0) {
  random::RandomStream rng(99, random::Purpose::kTest, tag, 0);
  Matrix out(rows, cols);
  for (Index j = 0; j < cols; ++j) {
    for (Index i = 0; i < rows; ++i) out(i, j) = scale * rng.Normal();
  }
  return out;
}

// Reference values from mpmath.digamma at 30 digits.
TEST(Digamma, MatchesKnownValues) {
  const double tol = 1e-12;
  EXPECT_NEAR(Digamma(1.0), -0.5772156649015329, tol);  // minus Euler-Mascheroni
  EXPECT_NEAR(Digamma(0.5), -1.9635100260214235, tol);
  EXPECT_NEAR(Digamma(10.0), 2.251752589066721, tol);
  EXPECT_NEAR(Digamma(2.5), 0.7031566406452432, tol);
  EXPECT_NEAR(Digamma(100.0), 4.600161852738087, tol);
  EXPECT_NEAR(Digamma(0.001), -1000.5755719318103, 1e-12 * 1000);
  EXPECT_NEAR(Digamma(-0.5), 0.03648997397857652, tol);
  EXPECT_NEAR(Digamma(-2.3), 3.317323157561823, 1e-11);
  EXPECT_TRUE(std::isnan(Digamma(0.0)));
  EXPECT_TRUE(std::isnan(Digamma(-3.0)));
}

TEST(Digamma, SatisfiesTheRecurrenceAcrossTheSeriesThreshold) {
  for (double x : {0.37, 1.0, 4.99, 5.5, 6.0, 7.25, 40.0}) {
    EXPECT_NEAR(Digamma(x + 1.0), Digamma(x) + 1.0 / x, 1e-13 * std::max(1.0, std::abs(Digamma(x)))) << x;
  }
}

TEST(Digamma, MatchesFiniteDifferenceOfLgamma) {
  for (double x : {0.01, 0.3, 1.7, 5.9, 6.1, 25.0, 1e3}) {
    // Central difference: truncation h^2 psi''(x) / 6 and rounding eps |lgamma| / h, both
    // below ~1e-9 with this step.
    const double h = 1e-5 * std::min(1.0, x);
    const double fd = (std::lgamma(x + h) - std::lgamma(x - h)) / (2 * h);
    EXPECT_NEAR(Digamma(x), fd, 1e-7 * std::max(1.0, std::abs(fd))) << "x = " << x;
  }
}

TEST(Dirichlet, LogDensityEqualsTheBetaDensityForTwoEntries) {
  const DirichletHead head = MakeHead(2, 1.0, false);
  // Closed forms: Beta(2, 3) = 12 y (1 - y)^2, Beta(1/2, 1/2) = 1 / (pi sqrt(y (1 - y))), Beta(1, 1) = 1.
  struct Case {
    double a, b;
    double (*density)(double);
  };
  const std::vector<Case> cases = {
      {2.0, 3.0, [](double y) { return 12.0 * y * (1 - y) * (1 - y); }},
      {0.5, 0.5, [](double y) { return 1.0 / (kPi * std::sqrt(y * (1 - y))); }},
      {1.0, 1.0, [](double) { return 1.0; }},
  };
  for (const Case& c : cases) {
    for (double y : {1e-6, 0.1, 0.5, 0.73, 0.999}) {
      Matrix log_y(2, 1), alpha(2, 1);
      log_y << std::log(y), std::log1p(-y);
      alpha << c.a, c.b;
      Vector lp(1);
      head.LogProb(log_y, alpha, lp);
      EXPECT_NEAR(lp[0], std::log(c.density(y)), 1e-12) << "Beta(" << c.a << ", " << c.b << ") at " << y;
    }
  }
}

TEST(Dirichlet, DensityIntegratesToOneOverTheTwoSimplex) {
  const DirichletHead head = MakeHead(3, 1.0, false);
  Matrix alpha(3, 1);
  alpha << 2.0, 3.0, 1.5;
  // Midpoint rule on the unit square mapped onto the triangle: y1 = u, y2 = (1 - u) v, Jacobian
  // (1 - u). The density vanishes like sqrt at the y3 = 0 edge, so the rule converges like n^-1.5.
  const int n = 600;
  double total = 0.0;
  Matrix log_y(3, 1);
  Vector lp(1);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double u = (i + 0.5) / n, v = (j + 0.5) / n;
      const double y1 = u, y2 = (1 - u) * v, y3 = (1 - u) * (1 - v);
      log_y << std::log(y1), std::log(y2), std::log(y3);
      head.LogProb(log_y, alpha, lp);
      total += std::exp(lp[0]) * (1 - u);
    }
  }
  total /= double(n) * n;
  EXPECT_NEAR(total, 1.0, 1e-4);
}

TEST(Dirichlet, GradientsMatchFiniteDifferences) {
  for (AlphaLink link : {AlphaLink::kSoftplus, AlphaLink::kExp}) {
    const DirichletHead head = MakeHead(3, 2.0, true, link);  // k = 4
    const Index K = head.k(), N = 5;
    const Matrix u = RandomMatrix(K, N, 1);
    Matrix alpha(K, N);
    head.Alpha(u, alpha);
    random::RandomStream rng(5, random::Purpose::kTest, 2, 0);
    Matrix log_y(K, N);
    head.Sample(alpha, rng, log_y);
    const Vector w = RandomMatrix(N, 1, 3);

    auto S_alpha = [&](const Matrix& al) {
      Vector lp(N);
      head.LogProb(log_y, al, lp);
      return w.dot(lp);
    };
    auto S_u = [&](const Matrix& uu) {
      Matrix al(K, N);
      head.Alpha(uu, al);
      return S_alpha(al);
    };
    Matrix dalpha(K, N), du(K, N);
    head.LogProbGradientAlpha(log_y, alpha, w, dalpha);
    head.LogProbGradient(log_y, u, w, du);

    const double h = 1e-6;
    Matrix fd_alpha(K, N), fd_u(K, N);
    for (Index n = 0; n < N; ++n) {
      for (Index i = 0; i < K; ++i) {
        Matrix up = alpha, down = alpha;
        up(i, n) += h;
        down(i, n) -= h;
        fd_alpha(i, n) = (S_alpha(up) - S_alpha(down)) / (2 * h);
        Matrix uup = u, udown = u;
        uup(i, n) += h;
        udown(i, n) -= h;
        fd_u(i, n) = (S_u(uup) - S_u(udown)) / (2 * h);
      }
    }
    const double e_alpha = RelativeError(dalpha, fd_alpha), e_u = RelativeError(du, fd_u);
    std::printf("%s link: d/dalpha rel. error %.3e, d/du rel. error %.3e\n",
                link == AlphaLink::kSoftplus ? "softplus" : "exp", e_alpha, e_u);
    EXPECT_LT(e_alpha, 1e-6);
    EXPECT_LT(e_u, 1e-6);
  }
}

TEST(Dirichlet, AlphaLinksAreStableAndFloored) {
  const DirichletHead soft = MakeHead(3, 1.0, false);
  Matrix u(3, 1), alpha(3, 1);
  u << 0.0, 800.0, -800.0;
  soft.Alpha(u, alpha);
  EXPECT_NEAR(alpha(0, 0), std::log(2.0) + 1e-3, 1e-15);
  EXPECT_NEAR(alpha(1, 0), 800.0 + 1e-3, 1e-12);
  EXPECT_EQ(alpha(2, 0), 1e-3);
  const DirichletHead ex = MakeHead(3, 1.0, false, AlphaLink::kExp);
  u << 0.0, 1.0, -800.0;
  ex.Alpha(u, alpha);
  EXPECT_NEAR(alpha(0, 0), 1.0 + 1e-3, 1e-15);
  EXPECT_NEAR(alpha(1, 0), std::exp(1.0) + 1e-3, 1e-15);
  EXPECT_EQ(alpha(2, 0), 1e-3);
}

// Gamma(alpha, 1) has mean alpha and variance alpha; the sample variance has variance
// (mu4 - sigma^4) / n with mu4 = 3 alpha^2 + 6 alpha.
TEST(GammaSampler, MeanAndVarianceMatchTheShapeWithinFourStandardErrors) {
  const int n = 200000;
  for (double alpha : {0.05, 0.3, 1.0, 2.5, 10.0}) {
    random::RandomStream rng(2024, random::Purpose::kTest, static_cast<std::uint64_t>(alpha * 1000), 0);
    double sum = 0.0, sum2 = 0.0;
    std::vector<double> draws(n);
    for (int i = 0; i < n; ++i) {
      draws[i] = SampleGamma(alpha, rng);
      ASSERT_GE(draws[i], 0.0);
      sum += draws[i];
    }
    const double mean = sum / n;
    for (double g : draws) sum2 += (g - mean) * (g - mean);
    const double var = sum2 / (n - 1);
    const double se_mean = std::sqrt(alpha / n);
    const double mu4 = 3 * alpha * alpha + 6 * alpha;
    const double se_var = std::sqrt((mu4 - alpha * alpha) / n);
    std::printf("alpha %.2f: mean %.5f (se %.1e), variance %.5f (se %.1e)\n", alpha, mean, se_mean, var,
                se_var);
    EXPECT_NEAR(mean, alpha, 4 * se_mean) << "alpha = " << alpha;
    EXPECT_NEAR(var, alpha, 4 * se_var) << "alpha = " << alpha;
  }
}

TEST(GammaSampler, IsAPureFunctionOfTheStream) {
  random::RandomStream a(1, random::Purpose::kPolicy, 3, 4), b(1, random::Purpose::kPolicy, 3, 4);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(SampleLogGamma(0.7, a), SampleLogGamma(0.7, b));
}

TEST(DirichletSampler, MeanIsAlphaOverItsSumAndDrawsLieOnTheSimplex) {
  Vector alpha(3);
  alpha << 0.5, 2.0, 4.5;
  const double alpha0 = alpha.sum();
  const int n = 100000;
  random::RandomStream rng(8, random::Purpose::kTest, 0, 0);
  Vector log_y(3), sum = Vector::Zero(3);
  for (int i = 0; i < n; ++i) {
    SampleLogDirichlet(alpha, rng, log_y);
    const Vector y = log_y.array().exp();
    ASSERT_NEAR(y.sum(), 1.0, 1e-14);
    sum += y;
  }
  const Vector mean = sum / n;
  for (int i = 0; i < 3; ++i) {
    const double e = alpha[i] / alpha0;
    const double se = std::sqrt(e * (1 - e) / (alpha0 + 1) / n);  // Var y_i = e (1 - e) / (alpha0 + 1)
    EXPECT_NEAR(mean[i], e, 4 * se) << "entry " << i;
  }
}

TEST(DirichletSampler, TinyConcentrationsStayFiniteInLogSpace) {
  Vector alpha = Vector::Constant(4, 1e-3), log_y(4);
  random::RandomStream rng(9, random::Purpose::kTest, 0, 0);
  for (int i = 0; i < 1000; ++i) {
    SampleLogDirichlet(alpha, rng, log_y);
    ASSERT_TRUE(log_y.allFinite());
    ASSERT_LE(log_y.maxCoeff(), 0.0);
    ASSERT_NEAR(log_y.array().exp().sum(), 1.0, 1e-12);
  }
}

TEST(Dirichlet, PowersAreFeasible) {
  const DirichletHead head = MakeHead(3, 6.0, true);
  const Matrix u = RandomMatrix(4, 6, 4);
  Matrix alpha(4, 6), log_y(4, 6), p(3, 6), mean(3, 6);
  head.Alpha(u, alpha);
  random::RandomStream rng(10, random::Purpose::kTest, 0, 0);
  head.Sample(alpha, rng, log_y);
  head.Power(log_y, p);
  head.MeanPower(alpha, mean);
  for (Index n = 0; n < 6; ++n) {
    EXPECT_LE(p.col(n).sum(), 6.0 * (1 + 1e-15));
    EXPECT_GE(p.col(n).minCoeff(), 0.0);
    EXPECT_NEAR(p.col(n).sum(), 6.0 * (1 - std::exp(log_y(3, n))), 1e-12);
    EXPECT_NEAR(mean.col(n).sum(), 6.0 * (1 - alpha(3, n) / alpha.col(n).sum()), 1e-12);
  }
  const DirichletHead full = MakeHead(3, 6.0, false);
  Matrix a3 = alpha.topRows(3), m3(3, 6);
  full.MeanPower(a3, m3);
  for (Index n = 0; n < 6; ++n) EXPECT_NEAR(m3.col(n).sum(), 6.0, 1e-12);
}

TEST(Dirichlet, OptionsValidateThemselves) {
  DirichletOptions o;
  o.m = 1;
  o.p_max = 1.0;
  EXPECT_THROW(o.Validate(), InputError);  // one entry: no distribution
  o.unused_power_entry = true;
  EXPECT_NO_THROW(o.Validate());
  o.alpha_floor = -1.0;
  EXPECT_THROW(o.Validate(), InputError);
  o.alpha_floor = 0.0;
  o.p_max = -2.0;
  EXPECT_THROW(DirichletHead{o}, InputError);
}

}  // namespace
}  // namespace wcs::policy

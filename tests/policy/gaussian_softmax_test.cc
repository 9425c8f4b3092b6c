#include "wcs/policy/gaussian_softmax.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::policy {
namespace {

using Eigen::Index;
using wcs::testing::RelativeError;

constexpr double kPi = 3.14159265358979323846;

Matrix RandomMatrix(Index rows, Index cols, std::uint64_t tag, double scale = 1.0) {
  random::RandomStream rng(777, random::Purpose::kTest, tag, 0);
  Matrix out(rows, cols);
  for (Index j = 0; j < cols; ++j) {
    for (Index i = 0; i < rows; ++i) out(i, j) = scale * rng.Normal();
  }
  return out;
}

GaussianSoftmaxHead MakeHead(int m, double p_max, bool extra, double lo = -5.0, double hi = 2.0) {
  GaussianSoftmaxOptions o;
  o.m = m;
  o.p_max = p_max;
  o.unused_power_logit = extra;
  o.log_std_min = lo;
  o.log_std_max = hi;
  return GaussianSoftmaxHead(o);
}

// S = sum_n w_n log pi(a_n | mu_n, s): the scalar whose gradients LogProbGradient returns.
double WeightedLogProb(const GaussianSoftmaxHead& head, const Matrix& a, const Matrix& mu,
                       const Matrix& log_std, const Vector& w) {
  Vector lp(mu.cols());
  head.LogProb(a, mu, log_std, lp);
  return w.dot(lp);
}

// S is smooth (polynomial in mu, smooth in s away from the clamp), so a central difference has
// O(h^2) truncation; h = 1e-6 balances that against rounding (|S| ~ 10, eps |S| / h ~ 1e-9).
constexpr double kStep = 1e-6;
// Relative agreement of analytic and finite-difference gradients.
constexpr double kGradientTolerance = 1e-6;

template <typename Fn>
Matrix CentralDifference(Matrix x, Fn f) {
  Matrix g(x.rows(), x.cols());
  for (Index j = 0; j < x.cols(); ++j) {
    for (Index i = 0; i < x.rows(); ++i) {
      const double saved = x(i, j);
      x(i, j) = saved + kStep;
      const double up = f(x);
      x(i, j) = saved - kStep;
      const double down = f(x);
      x(i, j) = saved;
      g(i, j) = (up - down) / (2 * kStep);
    }
  }
  return g;
}

TEST(GaussianSoftmax, LogProbMatchesTheProductOfNormalDensities) {
  const GaussianSoftmaxHead head = MakeHead(4, 3.0, false);
  const Matrix mu = RandomMatrix(4, 6, 1);
  const Matrix a = RandomMatrix(4, 6, 2);
  const Matrix log_std = RandomMatrix(4, 1, 3, 0.5);
  Vector lp(6);
  head.LogProb(a, mu, log_std, lp);
  for (Index n = 0; n < 6; ++n) {
    double density = 1.0;
    for (Index i = 0; i < 4; ++i) {
      const double sigma = std::exp(log_std(i, 0));
      const double d = a(i, n) - mu(i, n);
      density *= std::exp(-d * d / (2 * sigma * sigma)) / (std::sqrt(2 * kPi) * sigma);
    }
    EXPECT_NEAR(lp[n], std::log(density), 1e-12) << "column " << n;
  }
  // Per-sample log-std gives the same result when its columns repeat the shared one.
  Vector lp2(6);
  head.LogProb(a, mu, log_std.replicate(1, 6), lp2);
  EXPECT_LT(RelativeError(lp2, lp), 1e-15);
}

TEST(GaussianSoftmax, GradientsMatchFiniteDifferencesInsideTheClamp) {
  for (bool extra : {false, true}) {
    const GaussianSoftmaxHead head = MakeHead(3, 2.0, extra);
    const Index K = head.k(), N = 5;
    const Matrix mu = RandomMatrix(K, N, 4);
    const Matrix a = RandomMatrix(K, N, 5);
    const Vector w = RandomMatrix(N, 1, 6);
    for (Index cols : {Index{1}, N}) {  // shared and per-sample log-std
      const Matrix log_std = RandomMatrix(K, cols, 7, 0.4);
      Matrix dmu(K, N), dls(K, cols);
      head.LogProbGradient(a, mu, log_std, w, dmu, dls);
      const Matrix fd_mu =
          CentralDifference(mu, [&](const Matrix& x) { return WeightedLogProb(head, a, x, log_std, w); });
      const Matrix fd_ls =
          CentralDifference(log_std, [&](const Matrix& s) { return WeightedLogProb(head, a, mu, s, w); });
      const double e_mu = RelativeError(dmu, fd_mu), e_ls = RelativeError(dls, fd_ls);
      std::printf("k = %d, log-std cols = %d: d/dmu rel. error %.3e, d/dlog_std rel. error %.3e\n",
                  static_cast<int>(K), static_cast<int>(cols), e_mu, e_ls);
      EXPECT_LT(e_mu, kGradientTolerance);
      EXPECT_LT(e_ls, kGradientTolerance);
    }
  }
}

TEST(GaussianSoftmax, LogStdGradientIsZeroOutsideTheClampAndOneSidedAtIt) {
  const double lo = -1.0, hi = 0.5;
  const GaussianSoftmaxHead head = MakeHead(4, 1.0, false, lo, hi);
  const Index N = 3;
  const Matrix mu = RandomMatrix(4, N, 8);
  const Matrix a = RandomMatrix(4, N, 9, 2.0);
  const Vector w = Vector::Constant(N, 1.0);
  Matrix log_std(4, 1);
  log_std << hi + 0.3, lo - 0.2, hi, lo;  // above, below, at the upper bound, at the lower bound
  Matrix dmu(4, N), dls(4, 1);
  head.LogProbGradient(a, mu, log_std, w, dmu, dls);

  auto S = [&](const Matrix& s) { return WeightedLogProb(head, a, mu, s, w); };
  const Matrix fd = CentralDifference(log_std, S);
  // Strictly outside: the function is flat, the central difference is exactly 0, and so is ours.
  EXPECT_EQ(fd(0, 0), 0.0);
  EXPECT_EQ(fd(1, 0), 0.0);
  EXPECT_EQ(dls(0, 0), 0.0);
  EXPECT_EQ(dls(1, 0), 0.0);
  // On the bound: the derivative from inside (second-order one-sided difference).
  const double h = 1e-5;
  for (Index i : {Index{2}, Index{3}}) {
    const double inward = (i == 2) ? -1.0 : 1.0;
    Matrix s1 = log_std, s2 = log_std;
    s1(i, 0) += inward * h;
    s2(i, 0) += inward * 2 * h;
    const double one_sided = inward * (-3 * S(log_std) + 4 * S(s1) - S(s2)) / (2 * h);
    EXPECT_NE(dls(i, 0), 0.0);
    EXPECT_NEAR(dls(i, 0), one_sided, 1e-6 * std::max(1.0, std::abs(one_sided))) << "entry " << i;
  }
  // mu's gradient uses the clamped sigma.
  const Matrix fd_mu =
      CentralDifference(mu, [&](const Matrix& x) { return WeightedLogProb(head, a, x, log_std, w); });
  EXPECT_LT(RelativeError(dmu, fd_mu), kGradientTolerance);
  EXPECT_EQ(head.ClampPass(hi), 1.0);
  EXPECT_EQ(head.ClampPass(std::nextafter(hi, 10.0)), 0.0);
}

TEST(GaussianSoftmax, GradientIsWeightedPerColumn) {
  const GaussianSoftmaxHead head = MakeHead(2, 1.0, false);
  const Matrix mu = RandomMatrix(2, 4, 10);
  const Matrix a = RandomMatrix(2, 4, 11);
  const Matrix log_std = RandomMatrix(2, 1, 12, 0.3);
  Vector w(4);
  w << 1.0, -2.0, 0.0, 0.5;
  Matrix dmu(2, 4), dls(2, 1), dmu1(2, 4), dls1(2, 1);
  head.LogProbGradient(a, mu, log_std, w, dmu, dls);
  head.LogProbGradient(a, mu, log_std, Vector::Ones(4), dmu1, dls1);
  for (Index n = 0; n < 4; ++n) EXPECT_LT((dmu.col(n) - w[n] * dmu1.col(n)).norm(), 1e-14);
  EXPECT_EQ(dmu.col(2).norm(), 0.0);
}

TEST(GaussianSoftmax, SampleIsMeanPlusClampedSigmaTimesZ) {
  const GaussianSoftmaxHead head = MakeHead(2, 1.0, true, -3.0, 1.0);
  const Matrix mu = RandomMatrix(3, 4, 13);
  const Matrix z = RandomMatrix(3, 4, 14);
  Matrix log_std(3, 1);
  log_std << -0.5, 5.0, -9.0;  // inside, clamped to 1, clamped to -3
  Matrix a(3, 4);
  head.Sample(mu, log_std, z, a);
  const Vector sigma = Vector(Eigen::Vector3d(std::exp(-0.5), std::exp(1.0), std::exp(-3.0)));
  EXPECT_LT(RelativeError(a, mu + sigma.asDiagonal() * z), 1e-15);
  // The log-probability of a sample is that of z under N(0, 1) minus sum log sigma.
  Vector lp(4);
  head.LogProb(a, mu, log_std, lp);
  for (Index n = 0; n < 4; ++n) {
    const double expected =
        -0.5 * z.col(n).squaredNorm() - sigma.array().log().sum() - 1.5 * std::log(2 * kPi);
    EXPECT_NEAR(lp[n], expected, 1e-12);
  }
}

TEST(GaussianSoftmax, PowerSumsToPmax) {
  const GaussianSoftmaxHead head = MakeHead(5, 6.0, false);
  const Matrix logits = RandomMatrix(5, 8, 15, 3.0);
  Matrix p(5, 8);
  head.Power(logits, p);
  for (Index n = 0; n < 8; ++n) {
    EXPECT_NEAR(p.col(n).sum(), 6.0, 1e-12);
    EXPECT_GE(p.col(n).minCoeff(), 0.0);
    // p_i proportional to exp(a_i).
    EXPECT_NEAR(p(1, n) / p(0, n), std::exp(logits(1, n) - logits(0, n)), 1e-12 * p(1, n) / p(0, n));
  }
}

TEST(GaussianSoftmax, UnusedPowerLogitKeepsTheSumAtMostPmax) {
  const GaussianSoftmaxHead head = MakeHead(3, 2.5, true);
  ASSERT_EQ(head.k(), 4);
  const Matrix logits = RandomMatrix(4, 8, 16, 2.0);
  Matrix p(3, 8);
  head.Power(logits, p);
  for (Index n = 0; n < 8; ++n) {
    const Vector e = logits.col(n).array().exp();
    EXPECT_LE(p.col(n).sum(), 2.5);
    EXPECT_NEAR(p.col(n).sum(), 2.5 * (1.0 - e[3] / e.sum()), 1e-12);
    EXPECT_GE(p.col(n).minCoeff(), 0.0);
  }
}

TEST(GaussianSoftmax, PowerIsStableForHugeLogits) {
  const GaussianSoftmaxHead head = MakeHead(3, 6.0, false);
  Matrix logits(3, 3);
  logits << 1e3, -1e3, 1e3,   //
      -1e3, -1e3, 1e3 - 1.0,  //
      0.0, -1e3 + 2.0, -1e3;
  Matrix p(3, 3);
  head.Power(logits, p);
  ASSERT_TRUE(p.allFinite());
  EXPECT_NEAR(p(0, 0), 6.0, 1e-12);
  // exp(-2000) relative to the top: zero to double precision (Eigen's vectorised exp stops at
  // the smallest normal numbers instead of 0, so "zero" is anything that small).
  EXPECT_GE(p(1, 0), 0.0);
  EXPECT_LE(p(1, 0), 1e-300);
  EXPECT_NEAR(p(2, 1), 6.0 / (1.0 + 2.0 * std::exp(-2.0)), 1e-12);
  EXPECT_NEAR(p(0, 2), 6.0 / (1.0 + std::exp(-1.0)), 1e-12);
  for (Index n = 0; n < 3; ++n) EXPECT_NEAR(p.col(n).sum(), 6.0, 1e-12);

  const GaussianSoftmaxHead extra = MakeHead(2, 6.0, true);
  Matrix big(3, 1), q(2, 1);
  big << -1e3, -1e3, 1e3;  // all power unused
  extra.Power(big, q);
  EXPECT_LE(q.sum(), 1e-300);
}

TEST(GaussianSoftmax, NonFiniteLogitsAreReported) {
  const GaussianSoftmaxHead head = MakeHead(2, 1.0, false);
  Matrix logits(2, 2), p(2, 2);
  logits << 0.0, std::nan(""), 1.0, 0.0;
  EXPECT_THROW(head.Power(logits, p), NumericalError);
}

TEST(GaussianSoftmax, MeanPowerIsSoftmaxOfTheMean) {
  const GaussianSoftmaxHead head = MakeHead(4, 3.0, false);
  const Matrix mu = RandomMatrix(4, 5, 17);
  Matrix p(4, 5);
  head.MeanPower(mu, p);
  for (Index n = 0; n < 5; ++n) {
    const Vector e = mu.col(n).array().exp();
    EXPECT_LT(RelativeError(p.col(n), 3.0 * e / e.sum()), 1e-14);
  }
}

TEST(GaussianSoftmax, EntropyIsThatOfTheClampedGaussian) {
  const GaussianSoftmaxHead head = MakeHead(2, 1.0, false, -5.0, 2.0);
  Matrix log_std(2, 1);
  log_std << 0.3, 7.0;
  const Vector h = head.Entropy(log_std);
  ASSERT_EQ(h.size(), 1);
  EXPECT_NEAR(h[0], 0.3 + 2.0 + (1.0 + std::log(2 * kPi)), 1e-14);
}

TEST(GaussianSoftmax, OptionsValidateThemselves) {
  GaussianSoftmaxOptions o;
  o.m = 3;
  o.p_max = 1.0;
  EXPECT_NO_THROW(o.Validate());
  o.p_max = 0.0;
  EXPECT_THROW(o.Validate(), InputError);
  o.p_max = 1.0;
  o.log_std_min = 2.0;
  o.log_std_max = 1.0;
  EXPECT_THROW(o.Validate(), InputError);
  o.log_std_min = -1.0;
  o.m = 0;
  EXPECT_THROW(GaussianSoftmaxHead{o}, InputError);
  o.m = 2;
  o.log_std_mode = LogStdMode::kPerSample;
  EXPECT_EQ(GaussianSoftmaxHead(o).network_outputs(), 4);
}

}  // namespace
}  // namespace wcs::policy

#include "wcs/policy/myopic_optimal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "wcs/channel/channel.h"
#include "wcs/common/random.h"

namespace wcs::policy {
namespace {

double Objective(const std::vector<double>& h, const std::vector<double>& D, const std::vector<double>& p) {
  double s = 0.0;
  for (std::size_t i = 0; i < h.size(); ++i) s += channel::SuccessProbability(h[i], p[i]) * D[i];
  return s;
}

// Brute force over a grid of the simplex sum p = p_max (m = 2 or 3).
double BruteForceBest(const std::vector<double>& h, const std::vector<double>& D, double p_max, int grid) {
  double best = -1.0;
  const int m = static_cast<int>(h.size());
  if (m == 2) {
    for (int a = 0; a <= grid; ++a) {
      const double p1 = p_max * a / grid;
      best = std::max(best, Objective(h, D, {p1, p_max - p1}));
    }
  } else {
    for (int a = 0; a <= grid; ++a)
      for (int b = 0; a + b <= grid; ++b) {
        const double p1 = p_max * a / grid, p2 = p_max * b / grid;
        best = std::max(best, Objective(h, D, {p1, p2, p_max - p1 - p2}));
      }
  }
  return best;
}

class WaterFillingVsBruteForce : public ::testing::TestWithParam<int> {};

TEST_P(WaterFillingVsBruteForce, ReachesTheBestGridPointForRandomInstances) {
  const int m = GetParam();
  const int grid = m == 2 ? 200000 : 1500;
  for (int trial = 0; trial < 20; ++trial) {
    random::RandomStream rs(17, random::Purpose::kTest, m, trial);
    std::vector<double> h(m), D(m), p(m);
    for (int i = 0; i < m; ++i) {
      h[i] = rs.Exponential(1.0);
      D[i] = trial % 5 == 0 && i == 0 ? 0.0 : 10.0 * rs.Uniform();  // some plants gain nothing
    }
    const double p_max = 0.5 + 5.0 * rs.Uniform();
    MyopicOptimalPolicy::WaterFill(h.data(), D.data(), m, p_max, p.data());
    double sum = 0.0;
    for (double v : p) {
      EXPECT_GE(v, 0.0);
      sum += v;
    }
    EXPECT_NEAR(sum, p_max, 1e-12 * p_max);
    const double ours = Objective(h, D, p);
    const double brute = BruteForceBest(h, D, p_max, grid);
    // The grid optimum is at most the true optimum; ours must not be worse than it beyond the
    // objective's variation over one grid cell (gradient <= max h D times the cell width).
    double lipschitz = 0.0;
    for (int i = 0; i < m; ++i) lipschitz = std::max(lipschitz, h[i] * D[i]);
    EXPECT_GE(ours, brute - 1e-12) << "trial " << trial;
    EXPECT_LE(ours, brute + 2.0 * lipschitz * p_max / grid) << "trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(SmallSystems, WaterFillingVsBruteForce, ::testing::Values(2, 3));

TEST(WaterFilling, SatisfiesTheKktConditions) {
  const std::vector<double> h = {0.3, 1.2, 2.5, 0.05}, D = {4.0, 1.0, 0.5, 3.0};
  std::vector<double> p(4);
  MyopicOptimalPolicy::WaterFill(h.data(), D.data(), 4, 3.0, p.data());
  // Active plants share one marginal gain nu = h D exp(-h p); inactive ones have h D <= nu.
  double nu = -1.0;
  for (int i = 0; i < 4; ++i) {
    if (p[i] > 0) {
      const double g = h[i] * D[i] * std::exp(-h[i] * p[i]);
      if (nu < 0) nu = g;
      EXPECT_NEAR(g, nu, 1e-9 * nu);
    }
  }
  ASSERT_GT(nu, 0.0);
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      EXPECT_LE(h[i] * D[i], nu * (1 + 1e-9));
    }
  }
}

TEST(WaterFilling, SplitsEquallyWhenNobodyGains) {
  const std::vector<double> h = {1.0, 0.0, 2.0}, D = {0.0, 5.0, 0.0};
  std::vector<double> p(3);
  MyopicOptimalPolicy::WaterFill(h.data(), D.data(), 3, 3.0, p.data());
  for (double v : p) EXPECT_DOUBLE_EQ(v, 1.0);
}

TEST(WaterFilling, ClosedFormAgreesWithBisection) {
  // Two methods for the same level: the sorted closed form against bisection on log nu, on
  // random instances with wide ranges of fading and gains, ties, and plants that gain nothing.
  double worst = 0.0;
  for (int m : {1, 2, 5, 10, 32, 33, 100, 1000}) {  // up to 32 candidates ranked, more sorted
    for (int trial = 0; trial < 200; ++trial) {
      random::RandomStream rs(23, random::Purpose::kTest, m, trial);
      std::vector<double> h(m), D(m), a(m), b(m);
      for (int i = 0; i < m; ++i) {
        h[i] = std::exp(6.0 * rs.Normal());  // fading over ~10 decades
        D[i] = rs.Uniform() < 0.2 ? 0.0 : std::exp(8.0 * rs.Normal());
        if (trial % 7 == 0 && i > 0) {  // exact ties of h D
          h[i] = h[0];
          D[i] = D[0];
        }
        if (trial % 11 == 0 && rs.Uniform() < 0.3) h[i] = -h[i];  // noisy negative fading
      }
      const double p_max = std::exp(2.0 * rs.Normal());
      MyopicOptimalPolicy::WaterFill(h.data(), D.data(), m, p_max, a.data());
      MyopicOptimalPolicy::WaterFillBisection(h.data(), D.data(), m, p_max, b.data());
      // Conditioning: the bisection stops when log nu is known to 1e-15 |log nu|, which moves an
      // active plant's power by that over its h; through the budget, every plant's power moves by
      // the same amount relative to p_max. So the two may differ by 1e-15 |log nu| / min active h
      // (large when a plant with a tiny h is active) besides the 1e-9 p_max of the closed form.
      double log_nu = 0.0, h_min = INFINITY;
      for (int i = 0; i < m; ++i)
        if (b[i] > 0 && h[i] > 0 && D[i] > 0) {  // an active plant
          log_nu = std::log(h[i] * D[i]) - h[i] * b[i];
          h_min = std::min(h_min, h[i]);
        }
      const double tol = 1e-9 + 4e-15 * std::max(1.0, std::abs(log_nu)) / (h_min * p_max);
      double sum = 0.0;
      for (int i = 0; i < m; ++i) {
        ASSERT_GE(a[i], 0.0);
        sum += a[i];
        const double err = std::abs(a[i] - b[i]) / p_max;
        worst = std::max(worst, std::min(err, 1e-9 * err / tol));  // in units of the 1e-9 budget
        ASSERT_LE(err, tol) << "m " << m << " trial " << trial << " plant " << i << ": " << a[i] << " vs " << b[i];
      }
      EXPECT_NEAR(sum, p_max, 1e-12 * p_max);
    }
  }
  std::printf("[ measure  ] closed form vs bisection: largest |difference| / tolerance x 1e-9: %.2e\n", worst);
}

TEST(WaterFilling, FallsBackWhenTheInverseFadingOverflows) {
  // 1 / h = inf for a subnormal fading of the plant with the largest h D: the closed form's
  // level degenerates and it defers to the bisection, which gives that plant the whole budget
  // (any positive gap divided by h exceeds p_max).
  const std::vector<double> h = {1e-310, 1.0, 0.5}, D = {1e308, 1e-3, 1e-3};
  std::vector<double> a(3), b(3);
  MyopicOptimalPolicy::WaterFill(h.data(), D.data(), 3, 2.0, a.data());
  MyopicOptimalPolicy::WaterFillBisection(h.data(), D.data(), 3, 2.0, b.data());
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(std::isfinite(a[i]));
    EXPECT_EQ(a[i], b[i]);
    sum += a[i];
  }
  EXPECT_NEAR(sum, 2.0, 1e-12);
  EXPECT_GT(a[0], 1.9);
}

TEST(MyopicOptimalPolicy, ScalarGainIsTheOpenMinusClosedLoopCost) {
  // x+ = a x + b u, u = -k x: D = (a^2 - (a - b k)^2) q x^2.
  const double a = 1.2, b = 0.1, k = 5.0, q = 2.0;
  const MyopicPlant mp = MakeMyopicPlant(Matrix::Constant(1, 1, a), Matrix::Constant(1, 1, b),
                                         Matrix::Constant(1, 1, k), Matrix::Constant(1, 1, q));
  EXPECT_NEAR(mp.M(0, 0), (a * a - (a - b * k) * (a - b * k)) * q, 1e-14);
}

}  // namespace
}  // namespace wcs::policy

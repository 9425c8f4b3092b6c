// rl::ComputeStatistics: hand-computed quantiles, log means, tail shares and win rates; intervals
// that do not depend on the thread count; and the coverage of the bootstrap intervals checked by
// simulation on log-normal costs, whose mean (and ratio of means) is known in closed form.

#include "wcs/rl/statistics.h"

#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "wcs/common/check.h"

namespace wcs::rl {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Vector Costs(const std::vector<double>& v) { return Eigen::Map<const Vector>(v.data(), static_cast<Eigen::Index>(v.size())); }

TEST(NormalQuantile, InvertsTheNormalCdfToTablePrecision) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-13);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(0.001), -3.090232306167813, 1e-12);
  EXPECT_NEAR(NormalCdf(1.0), 0.8413447460685429, 1e-15);
}

TEST(SortedQuantile, InterpolatesBetweenOrderStatisticsAsRsType7) {
  // R: quantile(c(1, 2, 3, 4, 10), c(0.9, 0.99)) = 7.6, 9.76.
  const std::vector<double> v = {1, 2, 3, 4, 10};
  EXPECT_DOUBLE_EQ(SortedQuantile(v, 0.9), 7.6);
  EXPECT_DOUBLE_EQ(SortedQuantile(v, 0.99), 9.76);
  EXPECT_DOUBLE_EQ(SortedQuantile(v, 0.5), 3.0);
  EXPECT_TRUE(std::isnan(SortedQuantile({}, 0.5)));
}

TEST(ComputeStatistics, GivesHandComputedTailStatisticsAndSkipsDivergedEpisodes) {
  // Policy 0 kept {1, 2, 3, 4, 10} (one diverged): mean 4, mean log = ln(240) / 5, the worst
  // ceil(0.05) = 1 episode carries 10 / 20 of the total.
  const std::vector<Vector> costs = {Costs({1, 2, kInf, 3, 4, 10}), Costs({2, 2, 5, 1, 8, 20})};
  const std::vector<std::vector<unsigned char>> div = {{0, 0, 1, 0, 0, 0}, {0, 0, 0, 0, 0, 0}};
  const Statistics st = ComputeStatistics(costs, div, 1);
  const CostStatistics& s = st.policies[0];
  EXPECT_EQ(s.summary.diverged, 1);
  EXPECT_DOUBLE_EQ(s.summary.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.quantile_90, 7.6);
  EXPECT_NEAR(s.mean_log, std::log(240.0) / 5, 1e-15);
  EXPECT_DOUBLE_EQ(s.worst_1pct_share, 0.5);
  EXPECT_LE(s.mean_ci.lower, 4.0);
  EXPECT_GE(s.mean_ci.upper, 4.0);
  // Paired on the 5 episodes where both are finite: policy 0 sums 20, policy 1 sums 33.
  const PairedStatistics& p = st.paired[0];
  EXPECT_EQ(p.pairs, 5);
  EXPECT_DOUBLE_EQ(p.ratio, 20.0 / 33.0);
  EXPECT_DOUBLE_EQ(p.difference, -13.0 / 5);
  // Wins of 0 against 1: 1<2, 2=2 (half), diverged vs 5 (loss), 3>1 (loss), 4<8, 10<20: 3.5 / 6.
  EXPECT_DOUBLE_EQ(p.win_rate, 3.5 / 6);
  EXPECT_DOUBLE_EQ(st.paired[1].ratio, 1.0);
  EXPECT_DOUBLE_EQ(st.paired[1].ratio_ci.lower, 1.0);
  EXPECT_DOUBLE_EQ(st.paired[1].win_rate, 0.5);
}

TEST(ComputeStatistics, GivesTheSameIntervalsForAnyThreadCountAndNewOnesForAnotherSeed) {
  std::mt19937_64 gen(3);
  std::lognormal_distribution<double> ln(0.0, 1.5);
  std::vector<double> a(3000), b(3000);
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = ln(gen);
    b[i] = a[i] * (0.8 + 0.4 * std::generate_canonical<double, 53>(gen));
  }
  const std::vector<Vector> costs = {Costs(a), Costs(b)};
  const std::vector<std::vector<unsigned char>> div(2, std::vector<unsigned char>(a.size(), 0));
  StatisticsOptions o;
  o.resamples = 500;
  const Statistics one = ComputeStatistics(costs, div, 0, o);
  o.threads = 3;
  const Statistics three = ComputeStatistics(costs, div, 0, o);
  EXPECT_EQ(one.policies[1].mean_ci.lower, three.policies[1].mean_ci.lower);
  EXPECT_EQ(one.paired[1].ratio_ci.upper, three.paired[1].ratio_ci.upper);
  o.seed = 2;
  const Statistics other = ComputeStatistics(costs, div, 0, o);
  EXPECT_NE(one.paired[1].ratio_ci.upper, other.paired[1].ratio_ci.upper);
}

TEST(ComputeStatistics, RejectsMismatchedInput) {
  const std::vector<Vector> costs = {Costs({1, 2}), Costs({1})};
  const std::vector<std::vector<unsigned char>> div = {{0, 0}, {0}};
  EXPECT_THROW(ComputeStatistics(costs, div, 0), InputError);
  EXPECT_THROW(ComputeStatistics({Costs({1, 2})}, {{0, 0}}, 1), InputError);
}

// Coverage by simulation. Costs X = exp(Z1) (log-normal, sigma 1: skewness 6.2, mean e^{1/2})
// and, paired with them as common random numbers make costs, Y = exp(mu + 0.8 Z1 + 0.6 Z2), whose
// mean ratio E[Y] / E[X] = e^mu. 2000 repetitions of n = 500 episodes, 499 resamples each; the
// binomial standard error of a 95% coverage over 2000 repetitions is 0.5%. Measured (docs/statistics.md):
// percentile 94.2% (mean) and 93.9% (ratio); BCa undercovers more on these samples (93.8% and
// 92.5% at n = 1000), which is why the percentile interval is the default.
struct Coverage {
  double mean = 0.0, ratio = 0.0;
};

Coverage MeasureCoverage(IntervalMethod method) {
  constexpr int kReps = 2000, kN = 500;
  constexpr double kMu = -0.1;
  const double true_mean = std::exp(0.5), true_ratio = std::exp(kMu);
  std::mt19937_64 gen(20261217);
  std::normal_distribution<double> normal;
  StatisticsOptions o;
  o.resamples = 499;
  o.method = method;
  int mean_hits = 0, ratio_hits = 0;
  std::vector<Vector> costs(2, Vector(kN));
  const std::vector<std::vector<unsigned char>> div(2, std::vector<unsigned char>(kN, 0));
  for (int r = 0; r < kReps; ++r) {
    for (int i = 0; i < kN; ++i) {
      const double z1 = normal(gen), z2 = normal(gen);
      costs[0][i] = std::exp(z1);
      costs[1][i] = std::exp(kMu + 0.8 * z1 + 0.6 * z2);
    }
    o.seed = static_cast<std::uint64_t>(r) + 1;
    const Statistics st = ComputeStatistics(costs, div, 0, o);
    mean_hits += st.policies[0].mean_ci.lower <= true_mean && true_mean <= st.policies[0].mean_ci.upper;
    ratio_hits += st.paired[1].ratio_ci.lower <= true_ratio && true_ratio <= st.paired[1].ratio_ci.upper;
  }
  return {static_cast<double>(mean_hits) / kReps, static_cast<double>(ratio_hits) / kReps};
}

TEST(ComputeStatistics, PercentileIntervalsCoverTheTrueLogNormalMeanAndRatioIn93To97PercentOf2000Repetitions) {
  const auto t0 = std::chrono::steady_clock::now();
  const Coverage c = MeasureCoverage(IntervalMethod::kPercentile);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("percentile bootstrap coverage over 2000 repetitions: mean %.2f%%, paired ratio %.2f%% (%.1f s)\n", 100 * c.mean,
              100 * c.ratio, seconds);
  EXPECT_GE(c.mean, 0.93);
  EXPECT_LE(c.mean, 0.97);
  EXPECT_GE(c.ratio, 0.93);
  EXPECT_LE(c.ratio, 0.97);
}

}  // namespace
}  // namespace wcs::rl

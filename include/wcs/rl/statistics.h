#pragma once
// Statistics for heavy-tailed test costs, of several policies evaluated on common random numbers:
// per policy the mean with a bootstrap confidence interval, quantiles, the mean of log cost and
// the share of the total cost that the worst 1% of episodes carry; for every policy against a
// reference the paired difference and ratio of means with their intervals and the win rate.
//
// The bootstrap resamples whole episodes (all policies' costs of an episode together, so the
// pairing of common random numbers is kept): resample b draws N episode indices uniformly with
// replacement from the counter-based stream (options.seed, Purpose::kBootstrap, b), so the
// intervals are a pure function of the costs and the seed, the same for any thread count.
//
// Intervals, from B = options.resamples replicates theta*_b of the statistic:
// kPercentile (the default) takes [Q((1 - level) / 2), Q((1 + level) / 2)], Q the quantile of the
// replicates (linear interpolation between order statistics at position alpha (B - 1)).
// kBCa (bias-corrected and accelerated; Efron 1987, Efron and Tibshirani 1993 ch. 14):
//   z0 = Phi^{-1}( (#{theta*_b < theta} + #{theta*_b = theta} / 2) / B ),
//   a  = sum_i (m - theta_(i))^3 / (6 [sum_i (m - theta_(i))^2]^{3/2}),  theta_(i) the jackknife
//        (leave-episode-i-out) estimate and m their mean,
//   alpha_1,2 = Phi( z0 + (z0 + z_q) / (1 - a (z0 + z_q)) ),  q = (1 -+ level) / 2,
//   interval = [Q(alpha_1), Q(alpha_2)].
// The percentile interval is the default because it covered better in the coverage test
// (tests/rl/statistics_test.cc, docs/statistics.md): on log-normal costs both undercover a little,
// BCa more.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "wcs/rl/simulate.h"

namespace wcs::rl {

enum class IntervalMethod { kBCa, kPercentile };
/// "BCa bootstrap" or "percentile bootstrap".
const char* ToString(IntervalMethod method);

struct StatisticsOptions {
  int resamples = 2000;            ///< B, bootstrap replicates
  double level = 0.95;             ///< nominal coverage of every interval
  IntervalMethod method = IntervalMethod::kPercentile;
  std::uint64_t seed = 1;          ///< bootstrap stream seed (EvaluatePolicies: the evaluation's seed)
  int threads = 1;                 ///< the result is identical for any value
};

struct Interval {
  double lower = std::numeric_limits<double>::quiet_NaN();
  double upper = std::numeric_limits<double>::quiet_NaN();
};

/// One policy's costs. Episodes that diverged (flag set, or a non-finite cost) are excluded from
/// every number here and counted in summary.diverged.
struct CostStatistics {
  CostSummary summary;   ///< Summarise(cost, diverged): episodes, diverged, mean, std_dev, std_error, median
  Interval mean_ci;      ///< bootstrap interval of summary.mean
  double quantile_90 = std::numeric_limits<double>::quiet_NaN();  ///< type-7 quantiles (R's default)
  double quantile_99 = std::numeric_limits<double>::quiet_NaN();
  /// Mean of ln(cost) over the finite episodes; NaN when one of them has cost <= 0.
  double mean_log = std::numeric_limits<double>::quiet_NaN();
  /// Sum of the ceil(0.01 n) largest costs over the sum of all n finite costs.
  double worst_1pct_share = std::numeric_limits<double>::quiet_NaN();
};

/// A policy k against the reference r on the episodes where both costs are finite ("pairs").
struct PairedStatistics {
  int pairs = 0;
  double difference = std::numeric_limits<double>::quiet_NaN();  ///< mean(c_k - c_r)
  Interval difference_ci;
  double ratio = std::numeric_limits<double>::quiet_NaN();       ///< mean(c_k) / mean(c_r)
  Interval ratio_ci;
  /// Fraction of episodes where k costs strictly less than r, ties counting one half; an episode
  /// is skipped when both costs are non-finite, and the finite one wins when one is. 0.5 when
  /// every episode is skipped.
  double win_rate = 0.5;
};

struct Statistics {
  StatisticsOptions options;
  int reference = 0;                       ///< index of the reference policy
  std::vector<CostStatistics> policies;    ///< one per policy, in input order
  std::vector<PairedStatistics> paired;    ///< paired[k]: policy k against the reference
};

/// The statistics of P policies' per-episode costs on common random numbers: costs[k] and
/// diverged[k] hold N entries each (episode e of every policy saw the same draws). reference in
/// [0, P). Throws InputError on mismatched sizes or options out of range (resamples >= 10,
/// level in (0, 1)).
Statistics ComputeStatistics(const std::vector<Vector>& costs, const std::vector<std::vector<unsigned char>>& diverged,
                             int reference, const StatisticsOptions& options = {});

/// The type-7 quantile of sorted values (linear interpolation between order statistics at
/// position q (n - 1)); NaN for an empty vector.
double SortedQuantile(const std::vector<double>& sorted, double q);
/// Standard normal CDF and its inverse (|error| < 1e-15 after one Newton step).
double NormalCdf(double z);
double NormalQuantile(double p);

}  // namespace wcs::rl

#include "wcs/rl/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::rl {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
__extension__ typedef unsigned __int128 Uint128;  // GCC and Clang

// The replicates and jackknife estimates of one statistic, and its interval from them.
Interval BootstrapInterval(double theta, std::vector<double> reps, const std::vector<double>& jack,
                           const StatisticsOptions& o) {
  if (!std::isfinite(theta)) return {};
  reps.erase(std::remove_if(reps.begin(), reps.end(), [](double v) { return !std::isfinite(v); }), reps.end());
  // A statistic undefined in more than a few resamples (e.g. almost every episode diverged) has
  // no interval.
  if (reps.size() < static_cast<std::size_t>(o.resamples) * 9 / 10) return {};
  std::sort(reps.begin(), reps.end());
  if (reps.front() == reps.back()) return {reps.front(), reps.back()};
  const double lo_q = 0.5 * (1.0 - o.level), hi_q = 0.5 * (1.0 + o.level);
  if (o.method == IntervalMethod::kPercentile) return {SortedQuantile(reps, lo_q), SortedQuantile(reps, hi_q)};
  const double B = static_cast<double>(reps.size());
  const auto below = std::lower_bound(reps.begin(), reps.end(), theta) - reps.begin();
  const auto not_above = std::upper_bound(reps.begin(), reps.end(), theta) - reps.begin();
  double frac = (static_cast<double>(below) + 0.5 * static_cast<double>(not_above - below)) / B;
  frac = std::clamp(frac, 1.0 / (B + 1.0), B / (B + 1.0));
  const double z0 = NormalQuantile(frac);
  // Acceleration from the jackknife; deviations scaled by the largest so cubes cannot overflow.
  double jm = 0.0;
  for (double v : jack) jm += v;
  jm /= static_cast<double>(jack.size());
  double scale = 0.0;
  for (double v : jack) scale = std::max(scale, std::abs(jm - v));
  double s2 = 0.0, s3 = 0.0;
  if (scale > 0.0 && std::isfinite(scale)) {
    for (double v : jack) {
      const double d = (jm - v) / scale;
      s2 += d * d;
      s3 += d * d * d;
    }
  }
  const double a = s2 > 0.0 ? s3 / (6.0 * std::pow(s2, 1.5)) : 0.0;
  auto adjusted = [&](double q) {
    const double z = z0 + NormalQuantile(q);
    return NormalCdf(z0 + z / (1.0 - a * z));
  };
  return {SortedQuantile(reps, adjusted(lo_q)), SortedQuantile(reps, adjusted(hi_q))};
}

}  // namespace

const char* ToString(IntervalMethod method) {
  return method == IntervalMethod::kBCa ? "BCa bootstrap" : "percentile bootstrap";
}

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double NormalQuantile(double p) {
  if (!(p > 0.0)) return p == 0.0 ? -std::numeric_limits<double>::infinity() : kNaN;
  if (!(p < 1.0)) return p == 1.0 ? std::numeric_limits<double>::infinity() : kNaN;
  // Acklam's rational approximation (relative error 1.15e-9), then one Halley step on erfc.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p > 1.0 - 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(1.0 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  const double e = NormalCdf(x) - p;
  const double u = e * std::sqrt(2.0 * M_PI) * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

double SortedQuantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return kNaN;
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double f = pos - static_cast<double>(lo);
  return f == 0.0 ? sorted[lo] : sorted[lo] + f * (sorted[hi] - sorted[lo]);
}

Statistics ComputeStatistics(const std::vector<Vector>& costs, const std::vector<std::vector<unsigned char>>& diverged,
                             int reference, const StatisticsOptions& options) {
  const int P = static_cast<int>(costs.size());
  WCS_REQUIRE(P > 0, "statistics: expected at least one policy, got none");
  WCS_REQUIRE(diverged.size() == costs.size(),
              "statistics: expected one divergence vector per policy (" << P << "), got " << diverged.size());
  WCS_REQUIRE(reference >= 0 && reference < P, "statistics: reference must be in [0, " << P << "), got " << reference);
  WCS_REQUIRE(options.resamples >= 10, "statistics: resamples must be >= 10, got " << options.resamples);
  WCS_REQUIRE(options.level > 0.0 && options.level < 1.0, "statistics: level must be in (0, 1), got " << options.level);
  WCS_REQUIRE(options.threads >= 1, "statistics: threads must be >= 1, got " << options.threads);
  const Eigen::Index N = costs[0].size();
  for (int k = 0; k < P; ++k) {
    WCS_REQUIRE(costs[k].size() == N && static_cast<Eigen::Index>(diverged[k].size()) == N,
                "statistics: policy " << k << " has " << costs[k].size() << " costs and " << diverged[k].size()
                                      << " divergence flags, expected " << N << " of each");
  }
  Statistics st;
  st.options = options;
  st.reference = reference;
  st.policies.resize(P);
  st.paired.resize(P);

  // Finite costs (0 where not) and their mask, per policy.
  std::vector<std::vector<double>> c(P, std::vector<double>(N, 0.0));
  std::vector<std::vector<unsigned char>> fin(P, std::vector<unsigned char>(N, 0));
  for (int k = 0; k < P; ++k)
    for (Eigen::Index e = 0; e < N; ++e)
      if (!diverged[k][e] && std::isfinite(costs[k][e])) {
        fin[k][e] = 1;
        c[k][e] = costs[k][e];
      }

  // Point estimates and jackknife (leave-one-episode-out) estimates.
  std::vector<double> pair_sum_k(P, 0.0), pair_sum_r(P, 0.0);
  std::vector<int> pair_n(P, 0);
  std::vector<std::vector<double>> jack_mean(P), jack_diff(P), jack_ratio(P);
  for (int k = 0; k < P; ++k) {
    CostStatistics& cs = st.policies[k];
    cs.summary = Summarise(costs[k], diverged[k]);
    std::vector<double> ok;
    ok.reserve(N);
    double sum = 0.0;
    for (Eigen::Index e = 0; e < N; ++e)
      if (fin[k][e]) {
        ok.push_back(c[k][e]);
        sum += c[k][e];
      }
    const auto n = static_cast<double>(ok.size());
    if (!ok.empty()) {
      double log_sum = 0.0;
      bool positive = true;
      for (double v : ok) {
        positive = positive && v > 0.0;
        log_sum += positive ? std::log(v) : 0.0;
      }
      cs.mean_log = positive ? log_sum / n : kNaN;
      std::vector<double> sorted = ok;
      std::sort(sorted.begin(), sorted.end());
      cs.quantile_90 = SortedQuantile(sorted, 0.90);
      cs.quantile_99 = SortedQuantile(sorted, 0.99);
      const auto worst = static_cast<std::size_t>(std::ceil(0.01 * n - 1e-9));
      double tail = 0.0;
      for (std::size_t i = 0; i < worst; ++i) tail += sorted[sorted.size() - 1 - i];
      cs.worst_1pct_share = sum > 0.0 ? tail / sum : kNaN;
      jack_mean[k].reserve(N);
      for (Eigen::Index e = 0; e < N; ++e)
        jack_mean[k].push_back(!fin[k][e] ? cs.summary.mean : n > 1 ? (sum - c[k][e]) / (n - 1) : kNaN);
    }

    PairedStatistics& ps = st.paired[k];
    double wins = 0.0;
    int judged = 0;
    for (Eigen::Index e = 0; e < N; ++e) {
      const bool fk = fin[k][e], fr = fin[reference][e];
      if (!fk && !fr) continue;
      ++judged;
      if (fk && fr) {
        ++pair_n[k];
        pair_sum_k[k] += c[k][e];
        pair_sum_r[k] += c[reference][e];
        wins += c[k][e] < c[reference][e] ? 1.0 : c[k][e] == c[reference][e] ? 0.5 : 0.0;
      } else {
        wins += fk ? 1.0 : 0.0;
      }
    }
    ps.win_rate = judged ? wins / judged : 0.5;
    ps.pairs = pair_n[k];
    if (pair_n[k] > 0) {
      const double np = pair_n[k];
      ps.difference = (pair_sum_k[k] - pair_sum_r[k]) / np;
      ps.ratio = pair_sum_k[k] / pair_sum_r[k];
      jack_diff[k].reserve(N);
      jack_ratio[k].reserve(N);
      for (Eigen::Index e = 0; e < N; ++e) {
        const bool both = fin[k][e] && fin[reference][e];
        jack_diff[k].push_back(!both ? ps.difference
                               : np > 1 ? (pair_sum_k[k] - pair_sum_r[k] - (c[k][e] - c[reference][e])) / (np - 1)
                                        : kNaN);
        jack_ratio[k].push_back(!both ? ps.ratio : (pair_sum_k[k] - c[k][e]) / (pair_sum_r[k] - c[reference][e]));
      }
    }
  }

  // Bootstrap replicates: resample b is a function of (seed, b) alone. A resample is held as the
  // number of times w_e each episode was drawn; its sums are then w' M for the columns of M below.
  const int B = options.resamples;
  Matrix cost_m(N, P), finite_m(N, P), pair_k(N, P), pair_r(N, P), pair_f(N, P);
  for (int k = 0; k < P; ++k)
    for (Eigen::Index e = 0; e < N; ++e) {
      const bool both = fin[k][e] && fin[reference][e];
      cost_m(e, k) = c[k][e];
      finite_m(e, k) = fin[k][e];
      pair_k(e, k) = both ? c[k][e] : 0.0;
      pair_r(e, k) = both ? c[reference][e] : 0.0;
      pair_f(e, k) = both ? 1.0 : 0.0;
    }
  std::vector<std::vector<double>> rep_mean(P, std::vector<double>(B)), rep_diff(P, std::vector<double>(B)),
      rep_ratio(P, std::vector<double>(B));
  const auto n_u = static_cast<std::uint64_t>(N);
  // The 5 P columns a resample takes dot products with, request 5 k + (cost, finite, pair_k,
  // pair_r, pair_f) of policy k. Most are repeats: with every episode finite, pair_k is cost,
  // pair_r is the reference's cost, and finite and pair_f are all ones. A column equal (bit for
  // bit) to an earlier one takes that one's dot product (the same products summed in the same
  // order: Eigen's dot of a vector and a matrix column starts at index 0 with unaligned loads,
  // whatever the addresses), and a column of ones gives N exactly (w holds integer counts that
  // sum to N; their sum is exact in any order). Resamples are unchanged to the bit.
  const Matrix* kinds[5] = {&cost_m, &finite_m, &pair_k, &pair_r, &pair_f};
  constexpr int kOnes = -1;
  std::vector<int> source(5 * P);  // request -> the request that computes it, or kOnes
  std::vector<int> computed;       // requests whose dot product a resample computes
  {
    std::vector<std::uint64_t> hash(5 * P);
    for (int q = 0; q < 5 * P; ++q) {
      const double* col = kinds[q % 5]->col(q / 5).data();
      std::uint64_t hsh = 0x9e3779b97f4a7c15ULL;
      bool ones = true;
      for (Eigen::Index e = 0; e < N; ++e) {
        std::uint64_t bits;
        std::memcpy(&bits, col + e, sizeof bits);
        hsh = (hsh ^ bits) * 0xbf58476d1ce4e5b9ULL;
        ones = ones && col[e] == 1.0;
      }
      hash[q] = hsh;
      source[q] = q;
      if (ones) {
        source[q] = kOnes;
        continue;
      }
      for (int earlier : computed)
        if (hash[earlier] == hsh &&
            std::memcmp(kinds[earlier % 5]->col(earlier / 5).data(), col, sizeof(double) * N) == 0) {
          source[q] = earlier;
          break;
        }
      if (source[q] == q) computed.push_back(q);
    }
  }
#pragma omp parallel num_threads(options.threads)
  {
    Vector w(N);
    std::vector<double> dot(5 * P);
    Eigen::RowVectorXd sum(P), cnt(P), psk(P), psr(P), pcnt(P);
#pragma omp for schedule(static)
    for (int b = 0; b < B; ++b) {
      random::RandomStream rs(options.seed, random::Purpose::kBootstrap, static_cast<std::uint64_t>(b), 0);
      w.setZero();
      for (Eigen::Index draw = 0; draw < N; ++draw) {
        // Uniform in [0, N): the high word of the 128-bit product (Lemire's method, unrejected:
        // bias below N / 2^64).
        const std::uint64_t r = rs.NextU64();
        const std::uint64_t hi = static_cast<std::uint64_t>((static_cast<Uint128>(r) * n_u) >> 64);
        w[static_cast<Eigen::Index>(hi)] += 1.0;
      }
      // Column by column: a policy's numbers do not depend on the other policies evaluated with it.
      for (int q : computed) dot[q] = w.dot(kinds[q % 5]->col(q / 5));
      auto value = [&](int q) { return source[q] == kOnes ? static_cast<double>(N) : dot[source[q]]; };
      for (int k = 0; k < P; ++k) {
        sum[k] = value(5 * k);
        cnt[k] = value(5 * k + 1);
        psk[k] = value(5 * k + 2);
        psr[k] = value(5 * k + 3);
        pcnt[k] = value(5 * k + 4);
      }
      for (int k = 0; k < P; ++k) {
        rep_mean[k][b] = cnt[k] > 0 ? sum[k] / cnt[k] : kNaN;
        rep_diff[k][b] = pcnt[k] > 0 ? (psk[k] - psr[k]) / pcnt[k] : kNaN;
        rep_ratio[k][b] = pcnt[k] > 0 ? psk[k] / psr[k] : kNaN;
      }
    }
  }
  for (int k = 0; k < P; ++k) {
    CostStatistics& cs = st.policies[k];
    PairedStatistics& ps = st.paired[k];
    if (!jack_mean[k].empty()) cs.mean_ci = BootstrapInterval(cs.summary.mean, std::move(rep_mean[k]), jack_mean[k], options);
    if (k == reference) {
      if (ps.pairs > 0) {
        ps.difference_ci = {0.0, 0.0};
        ps.ratio_ci = {1.0, 1.0};
      }
      continue;
    }
    if (!jack_diff[k].empty()) {
      ps.difference_ci = BootstrapInterval(ps.difference, std::move(rep_diff[k]), jack_diff[k], options);
      ps.ratio_ci = BootstrapInterval(ps.ratio, std::move(rep_ratio[k]), jack_ratio[k], options);
    }
  }
  return st;
}

}  // namespace wcs::rl

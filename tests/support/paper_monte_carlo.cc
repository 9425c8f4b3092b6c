#include "tests/support/paper_monte_carlo.h"

#include <cmath>
#include <random>

namespace wcs::testing {

McEstimate Estimate(const std::vector<double>& cost) {
  const double n = static_cast<double>(cost.size());
  double s = 0, s2 = 0, l = 0, l2 = 0;
  for (double c : cost) {
    s += c;
    s2 += c * c;
    l += std::log(c);
    l2 += std::log(c) * std::log(c);
  }
  const double mean = s / n, log_mean = l / n;
  return {mean, std::sqrt((s2 - n * mean * mean) / (n - 1) / n), log_mean,
          std::sqrt((l2 - n * log_mean * log_mean) / (n - 1) / n)};
}

McEstimate IndependentMonteCarlo(Baseline baseline, int episodes, int T, std::uint64_t seed) {
  constexpr int m = 10;
  constexpr double p_max = 3.0, Ts = 0.1, obs_sd = 0.6324555320336759;  // sqrt(0.4)
  std::vector<double> a(m), b(m), K(m);
  for (int i = 0; i < m; ++i) {
    const double alpha = 0.5 + 1.5 * i / (m - 1);
    a[i] = std::exp(alpha * Ts);
    b[i] = (a[i] - 1.0) / alpha;
    // Scalar DARE, q = 1, r = 0.1: b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0, positive root.
    const double q = 1.0, r = 0.1;
    const double c1 = r - a[i] * a[i] * r - q * b[i] * b[i];
    const double P = (-c1 + std::sqrt(c1 * c1 + 4.0 * b[i] * b[i] * q * r)) / (2.0 * b[i] * b[i]);
    K[i] = a[i] * b[i] * P / (r + b[i] * b[i] * P);
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::exponential_distribution<double> fading(1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<double> costs;
  std::vector<double> x(m), x_obs(m), h(m), p(m);
  for (int e = 0; e < episodes; ++e) {
    for (int i = 0; i < m; ++i) x[i] = normal(rng);
    double cost = 0.0;
    for (int t = 0; t < T; ++t) {
      double total = 0.0;
      for (int i = 0; i < m; ++i) {
        h[i] = fading(rng);
        x_obs[i] = x[i] + obs_sd * normal(rng);
        const double h_obs = h[i] + obs_sd * normal(rng);
        (void)h_obs;
        total += std::abs(x_obs[i]);
      }
      for (int i = 0; i < m; ++i)
        p[i] = baseline == Baseline::kEqual || total == 0.0 ? p_max / m : p_max * std::abs(x_obs[i]) / total;
      double r = 0.0;
      for (int i = 0; i < m; ++i) {
        const bool ok = uniform(rng) < 1.0 - std::exp(-h[i] * p[i]);
        const double u = ok ? -K[i] * x[i] : 0.0;
        x[i] = a[i] * x[i] + b[i] * u + normal(rng);
        r += x[i] * x[i];
      }
      cost += r;
    }
    costs.push_back(cost);
  }
  return Estimate(costs);
}

McEstimate IndependentRoundRobinMonteCarlo(int m, int episodes, int T, std::uint64_t seed) {
  constexpr double p_max = 3.0, Ts = 0.1, obs_sd = 0.6324555320336759;  // sqrt(0.4)
  std::vector<double> a(m), b(m), K(m);
  for (int i = 0; i < m; ++i) {
    const double alpha = m == 1 ? 0.5 : 0.5 + 1.5 * i / (m - 1);
    a[i] = std::exp(alpha * Ts);
    b[i] = (a[i] - 1.0) / alpha;
    const double q = 1.0, r = 0.1;
    const double c1 = r - a[i] * a[i] * r - q * b[i] * b[i];
    const double P = (-c1 + std::sqrt(c1 * c1 + 4.0 * b[i] * b[i] * q * r)) / (2.0 * b[i] * b[i]);
    K[i] = a[i] * b[i] * P / (r + b[i] * b[i] * P);
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::exponential_distribution<double> fading(1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<double> costs, x(m), h(m);
  for (int e = 0; e < episodes; ++e) {
    for (int i = 0; i < m; ++i) x[i] = normal(rng);
    double cost = 0.0;
    for (int t = 0; t < T; ++t) {
      for (int i = 0; i < m; ++i) h[i] = fading(rng);  // observations are not used by round-robin
      double r = 0.0;
      for (int i = 0; i < m; ++i) {
        const double p = i == t % m ? p_max : 0.0;
        const bool ok = uniform(rng) < 1.0 - std::exp(-h[i] * p);
        const double u = ok ? -K[i] * x[i] : 0.0;
        x[i] = a[i] * x[i] + b[i] * u + normal(rng);
        r += x[i] * x[i];
      }
      cost += r;
    }
    costs.push_back(cost);
  }
  (void)obs_sd;
  return Estimate(costs);
}

}  // namespace wcs::testing

// The scheduling head: its Plackett-Luce log-probability against a brute-force enumeration of
// every ordered choice and every set, against the frequencies of an independent Gumbel sampler,
// and its gradient against central finite differences.

#include "wcs/policy/scheduling_head.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace wcs::policy {
namespace {

// Every ordered choice of N distinct plants out of m (m! / (m - N)! sequences).
void Sequences(int m, int N, std::vector<int>* cur, std::vector<std::vector<int>>* out) {
  if (static_cast<int>(cur->size()) == N) {
    out->push_back(*cur);
    return;
  }
  for (int i = 0; i < m; ++i) {
    if (std::find(cur->begin(), cur->end(), i) != cur->end()) continue;
    cur->push_back(i);
    Sequences(m, N, cur, out);
    cur->pop_back();
  }
}

std::vector<std::vector<int>> AllSequences(int m, int N) {
  std::vector<std::vector<int>> out;
  std::vector<int> cur;
  Sequences(m, N, &cur, &out);
  return out;
}

// The probability of an ordered choice written directly from the sequential definition: pick
// c_1 with probability w_{c_1} / sum w, then c_2 among the rest, ... (w = e^mu).
double DirectProbability(const std::vector<double>& mu, const std::vector<int>& c) {
  std::vector<double> w(mu.size());
  for (std::size_t i = 0; i < mu.size(); ++i) w[i] = std::exp(mu[i]);
  double prob = 1.0;
  for (int ck : c) {
    double z = 0.0;
    for (double v : w) z += v;
    prob *= w[ck] / z;
    w[ck] = 0.0;
  }
  return prob;
}

TEST(SchedulingHead, ChoiceProbabilitiesOfEveryOrderingSumToOneAndMatchTheSequentialDefinition) {
  const std::vector<double> mu = {0.3, -1.2, 2.0, 0.0, 0.7};
  for (int N = 1; N <= 5; ++N) {
    double total = 0.0;
    for (const std::vector<int>& c : AllSequences(5, N)) {
      const double lp = SchedulingHead::ChoiceLogProb(mu.data(), 5, c.data(), N);
      EXPECT_NEAR(std::exp(lp), DirectProbability(mu, c), 1e-14);
      total += std::exp(lp);
    }
    EXPECT_NEAR(total, 1.0, 1e-13) << "N = " << N;
  }
  // N = 1 is the softmax.
  double z = 0.0;
  for (double v : mu) z += std::exp(v);
  const int c2 = 2;
  EXPECT_NEAR(SchedulingHead::ChoiceLogProb(mu.data(), 5, &c2, 1), mu[2] - std::log(z), 1e-14);
}

TEST(SchedulingHead, GumbelTopNFrequenciesMatchTheEnumeratedOrderingAndSetProbabilities) {
  constexpr int m = 4, N = 2, kDraws = 200000;
  const std::vector<double> mu_v = {0.5, -0.4, 1.1, 0.0};
  const SchedulingHead head(m, N, 1.0);
  Matrix mu(m, kDraws), E(m, kDraws);
  for (int i = 0; i < m; ++i) mu.row(i).setConstant(mu_v[i]);
  std::mt19937_64 rng(77);
  std::exponential_distribution<double> exp1(1.0);
  for (Eigen::Index j = 0; j < E.size(); ++j) E.data()[j] = exp1(rng);
  IndexMatrix c(N, kDraws);
  head.Choose(mu, E, c);
  // An independent sampler: argsort of mu + Gumbel noise, G = -ln(-ln U).
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::map<std::vector<int>, int> seq_head, seq_ref, set_head;
  for (int e = 0; e < kDraws; ++e) {
    std::vector<int> s = {c(0, e), c(1, e)};
    ++seq_head[s];
    std::sort(s.begin(), s.end());
    ++set_head[s];
    std::vector<std::pair<double, int>> key;
    for (int i = 0; i < m; ++i) key.push_back({-(mu_v[i] - std::log(-std::log(uniform(rng)))), i});
    std::sort(key.begin(), key.end());
    ++seq_ref[{key[0].second, key[1].second}];
  }
  for (const std::vector<int>& s : AllSequences(m, N)) {
    const double p = std::exp(SchedulingHead::ChoiceLogProb(mu_v.data(), m, s.data(), N));
    const double se = std::sqrt(p * (1 - p) / kDraws);
    EXPECT_NEAR(seq_head[s] / double(kDraws), p, 5 * se);
    EXPECT_NEAR(seq_ref[s] / double(kDraws), p, 5 * se);
  }
  // Sets: P(S) = sum over the orderings of S.
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j) {
      const std::vector<int> ij = {i, j}, ji = {j, i};
      const double p = std::exp(SchedulingHead::ChoiceLogProb(mu_v.data(), m, ij.data(), N)) +
                       std::exp(SchedulingHead::ChoiceLogProb(mu_v.data(), m, ji.data(), N));
      EXPECT_NEAR(set_head[ij] / double(kDraws), p, 5 * std::sqrt(p * (1 - p) / kDraws));
    }
}

TEST(SchedulingHead, LogProbIsThePlackettLuceTermPlusTheGaussianDensityOfTheChosenLogits) {
  const SchedulingHead head(4, 2, 3.0);
  Matrix mu(4, 1), a(4, 1);
  mu << 0.2, -0.5, 1.0, 0.3;
  a << 0.9, 99.0, 0.4, -7.0;  // a of plants 1 and 3 are not chosen and must not matter
  IndexMatrix c(2, 1);
  c << 2, 0;
  Vector lp(1);
  const double sigma = 0.4;
  head.LogProb(c, a, mu, sigma, lp);
  const double w2 = std::exp(1.0), w0 = std::exp(0.2);
  const double z = w0 + std::exp(-0.5) + w2 + std::exp(0.3);
  const double pl = std::log(w2 / z) + std::log(w0 / (z - w2));
  auto gauss = [&](double x, double m) {
    return -0.5 * std::pow((x - m) / sigma, 2) - std::log(sigma) - 0.5 * std::log(2 * M_PI);
  };
  EXPECT_NEAR(lp[0], pl + gauss(0.4, 1.0) + gauss(0.9, 0.2), 1e-13);
}

TEST(SchedulingHead, GradientMatchesCentralFiniteDifferences) {
  constexpr int m = 6, N = 3, n = 4;
  const SchedulingHead head(m, N, 2.0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix mu(m, n), a(m, n);
  for (Eigen::Index j = 0; j < mu.size(); ++j) {
    mu.data()[j] = normal(rng);
    a.data()[j] = mu.data()[j] + 0.3 * normal(rng);
  }
  IndexMatrix c(N, n);
  c << 0, 5, 2, 1, 3, 1, 4, 0, 4, 0, 3, 5;
  Vector w(n);
  w << 0.7, -1.3, 0.0, 2.1;
  const double sigma = 0.3;
  Matrix dmu(m, n);
  head.LogProbGradient(c, a, mu, sigma, w, dmu);
  auto S = [&](const Matrix& x) {
    Vector lp(n);
    head.LogProb(c, a, x, sigma, lp);
    return w.dot(lp);
  };
  const double h = 1e-6;
  for (Eigen::Index j = 0; j < mu.size(); ++j) {
    Matrix up = mu, dn = mu;
    up.data()[j] += h;
    dn.data()[j] -= h;
    EXPECT_NEAR(dmu.data()[j], (S(up) - S(dn)) / (2 * h), 1e-6) << "entry " << j;
  }
}

TEST(SchedulingHead, PowersGoToExactlyTheChosenPlantsAndSumToTheBudget) {
  const SchedulingHead head(5, 2, 3.0);
  Matrix mu(5, 2);
  mu << 0.1, 4.0,  //
      2.0, 4.0,    //
      -1.0, 0.0,   //
      2.0, 1.0,    //
      0.5, 4.0;
  Matrix p(5, 2);
  head.MeanPower(mu, p);
  // Column 0: plants 1 and 3 (a tie, equal shares). Column 1: a three-way tie at 4, the lower
  // indices 0 and 1 win.
  EXPECT_NEAR(p(1, 0), 1.5, 1e-15);
  EXPECT_NEAR(p(3, 0), 1.5, 1e-15);
  EXPECT_EQ((p.col(0).array() > 0).count(), 2);
  EXPECT_NEAR(p(0, 1), 1.5, 1e-15);
  EXPECT_NEAR(p(1, 1), 1.5, 1e-15);
  EXPECT_EQ((p.col(1).array() > 0).count(), 2);
  IndexMatrix c(2, 1);
  c << 4, 2;
  Matrix a(5, 1), q(5, 1);
  a << 9, 9, 0.0, 9, std::log(2.0);
  head.Power(a, c, q);
  EXPECT_NEAR(q(4, 0), 2.0, 1e-15);
  EXPECT_NEAR(q(2, 0), 1.0, 1e-15);
  EXPECT_EQ(q(0, 0) + q(1, 0) + q(3, 0), 0.0);
}

}  // namespace
}  // namespace wcs::policy

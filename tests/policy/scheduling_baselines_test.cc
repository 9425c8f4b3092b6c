// The scheduling baselines (round-robin, largest-x-first, max-weight) and the channel rule:
// which plants each picks, how it splits the power, and that with N = m they are the unscheduled
// baselines.

#include "wcs/policy/scheduling_baselines.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/policy/baselines.h"

namespace wcs::policy {
namespace {

SystemLayout ScalarLayout(int m, double p_max, int channels) {
  SystemLayout layout;
  for (int i = 0; i < m; ++i) layout.plants.push_back({"p" + std::to_string(i), i, 1, Vector::Zero(1), Matrix::Identity(1, 1)});
  layout.state_dim = m;
  layout.p_max = p_max;
  layout.channels = channels;
  return layout;
}

// Scalar plants x+ = a x + b u, u = -K x, Q = 1: M = a^2 - (a - b K)^2.
MyopicGain ScalarGain(const SystemLayout& layout) {
  std::vector<MyopicPlant> plants;
  for (int i = 0; i < layout.m(); ++i) {
    const double a = 1.05 + 0.02 * i, b = 0.1, K = 3.0 + 0.1 * i;
    plants.push_back(MakeMyopicPlant(Matrix::Constant(1, 1, a), Matrix::Constant(1, 1, b), Matrix::Constant(1, 1, K),
                                     Matrix::Identity(1, 1)));
  }
  return MyopicGain(layout, std::move(plants));
}

Matrix RandomMatrix(int r, int c, std::uint64_t seed, bool positive = false) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::exponential_distribution<double> exp1(1.0);
  Matrix x(r, c);
  for (Eigen::Index j = 0; j < x.size(); ++j) x.data()[j] = positive ? exp1(rng) : normal(rng);
  return x;
}

TEST(RoundRobin, ServesNPlantsInTurnWithEqualSharesAndEveryPlantOncePerCycle) {
  const SystemLayout layout = ScalarLayout(6, 3.0, 2);
  const RoundRobinPolicy rr(layout);
  const Matrix x = Matrix::Zero(6, 3), h = Matrix::Ones(6, 3);
  Matrix p(6, 3);
  Vector served = Vector::Zero(6);
  for (int t = 0; t < 3; ++t) {
    rr.Allocate(Observation(x, h, t), p);
    for (int e = 0; e < 3; ++e) {
      for (int i = 0; i < 6; ++i) {
        const bool on = i == (2 * t) % 6 || i == (2 * t + 1) % 6;
        EXPECT_EQ(p(i, e), on ? 1.5 : 0.0) << "t " << t << " plant " << i;
      }
    }
    served += (p.col(0).array() > 0).cast<double>().matrix();
  }
  EXPECT_EQ(served, Vector::Ones(6));
  // N does not divide m: the turn wraps around (step 1 of m = 5, N = 2 serves plants 2 and 3; step 2, 4 and 0).
  const RoundRobinPolicy rr5(ScalarLayout(5, 1.0, 2));
  Matrix q(5, 1);
  rr5.Allocate(Observation(Matrix::Zero(5, 1), Matrix::Ones(5, 1), 2), q);
  EXPECT_EQ(q(4, 0), 0.5);
  EXPECT_EQ(q(0, 0), 0.5);
  EXPECT_EQ(q.sum(), 1.0);
}

TEST(LargestFirst, PicksTheNLargestDeviationsAndSplitsAsControlAwareAmongThem) {
  const SystemLayout layout = ScalarLayout(5, 2.0, 2);
  const LargestFirstPolicy lf(layout);
  Matrix x(5, 2);
  x << 0.5, 0.0,  //
      -3.0, 0.0,  //
      1.0, 0.0,   //
      2.0, 0.0,   //
      -0.1, 0.0;
  Matrix p(5, 2);
  lf.Allocate(Observation(x, Matrix::Ones(5, 2)), p);
  EXPECT_NEAR(p(1, 0), 2.0 * 3.0 / 5.0, 1e-15);
  EXPECT_NEAR(p(3, 0), 2.0 * 2.0 / 5.0, 1e-15);
  EXPECT_EQ((p.col(0).array() > 0).count(), 2);
  // All at equilibrium: a tie, the two lowest indices with p_max / N each.
  EXPECT_EQ(p(0, 1), 1.0);
  EXPECT_EQ(p(1, 1), 1.0);
  EXPECT_EQ(p.col(1).tail(3).sum(), 0.0);
}

TEST(MaxWeight, PicksTheLargestFadingTimesGainAndWaterFillsAmongThem) {
  const SystemLayout layout = ScalarLayout(5, 3.0, 2);
  const MyopicGain gain = ScalarGain(layout);
  const MaxWeightPolicy mw(gain);
  const Matrix x = RandomMatrix(5, 50, 3), h = RandomMatrix(5, 50, 4, true);
  Matrix p(5, 50), D(5, 50);
  mw.Allocate(Observation(x, h), p);
  gain.Compute(x, D);
  for (int e = 0; e < 50; ++e) {
    EXPECT_LE((p.col(e).array() > 0).count(), 2);
    EXPECT_NEAR(p.col(e).sum(), 3.0, 1e-12);
    // The two plants of the largest h D.
    std::vector<std::pair<double, int>> w;
    for (int i = 0; i < 5; ++i) w.push_back({-h(i, e) * D(i, e), i});
    std::sort(w.begin(), w.end());
    const int i = std::min(w[0].second, w[1].second), j = std::max(w[0].second, w[1].second);
    EXPECT_NEAR(p(i, e) + p(j, e), 3.0, 1e-12);
    // Their split maximises q(h_i, p) D_i + q(h_j, 3 - p) D_j: compare with a fine grid.
    auto gain_of = [&](double pi) {
      return (1 - std::exp(-h(i, e) * pi)) * D(i, e) + (1 - std::exp(-h(j, e) * (3 - pi))) * D(j, e);
    };
    double best = -1e300;
    for (int k = 0; k <= 30000; ++k) best = std::max(best, gain_of(3.0 * k / 30000));
    EXPECT_GE(gain_of(p(i, e)), best - 1e-8);
  }
}

TEST(SchedulingBaselines, WithAsManyChannelsAsPlantsAreTheUnscheduledBaselines) {
  for (int channels : {0, 4}) {
    const SystemLayout layout = ScalarLayout(4, 3.0, channels);
    const Matrix x = RandomMatrix(4, 30, 8), h = RandomMatrix(4, 30, 9, true);
    Matrix a(4, 30), b(4, 30);
    RoundRobinPolicy(layout).Allocate(Observation(x, h, 3), a);
    EqualPolicy(layout).Allocate(Observation(x, h, 3), b);
    EXPECT_EQ(a, b);
    LargestFirstPolicy(layout).Allocate(Observation(x, h), a);
    ControlAwarePolicy(layout).Allocate(Observation(x, h), b);
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-14);
    MaxWeightPolicy(ScalarGain(layout)).Allocate(Observation(x, h), a);
    MyopicOptimalPolicy(ScalarGain(layout)).Allocate(Observation(x, h), b);
    EXPECT_EQ(a, b);
  }
}

TEST(CheckChannels, NamesThePolicyThatGivesPowerToMorePlantsThanChannels) {
  const SystemLayout layout = ScalarLayout(4, 1.0, 2);
  Matrix p = Matrix::Zero(4, 2);
  p(0, 1) = p(2, 1) = 0.5;
  EXPECT_NO_THROW(CheckChannels(layout, p, "policy 'x'"));
  p(3, 1) = 0.1;
  try {
    CheckChannels(layout, p, "policy 'mine'");
    FAIL() << "expected a logic_error";
  } catch (const std::logic_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("policy 'mine' gave power to 3 plants in column 1"), std::string::npos) << what;
    EXPECT_NE(what.find("channel.channels = 2"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(CheckChannels(ScalarLayout(4, 1.0, 0), Matrix::Ones(4, 2), "equal"));
}

}  // namespace
}  // namespace wcs::policy

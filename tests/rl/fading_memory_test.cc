// observation.fading_memory (docs/channel-models.md, "Fading memory"): the access point keeps the
// last K fading observations. The environment's h_past is checked against a history recorded by
// the test from a run without memory (which must otherwise be the same run: memory changes no
// draw); a deep-set policy with memory stays permutation-equivariant when the plants' earlier
// observations are permuted with them (so plant i's features hold plant i's history); training
// with memory is bitwise identical for one and two threads and learns.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "wcs/rl/simulate.h"
#include "small_training.h"

namespace wcs::rl {
namespace {

ScenarioSpec MemoryScenario(int memory, double rho = 0.9) {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy, 4);
  s.channel.fading = channel::FadingModel::kGaussMarkov;
  s.channel.correlation.assign(4, rho);
  s.fading_memory = memory;
  s.train_episodes = 100;
  s.train_horizon = 20;
  s.test_horizon = 20;
  return s;
}

TEST(FadingMemory, EnvironmentKeepsTheLastKObservationsAndRepeatsStepZeroBeforeIt) {
  constexpr int K = 3, kN = 5, kSteps = 12;
  const System with(MemoryScenario(K)), without(MemoryScenario(0));
  Environment a(with, kN), b(without, kN);
  a.Reset(4, 20, kN);
  b.Reset(4, 20, kN);
  const Matrix p = Matrix::Constant(4, kN, 0.5);
  std::vector<Matrix> history;  // h_obs of the run without memory, step by step
  for (int t = 0; t < kSteps; ++t) {
    a.Observe();
    b.Observe();
    history.push_back(Matrix(b.h_obs()));
    ASSERT_EQ(a.h_past().rows(), K * 4);
    ASSERT_EQ(a.h_past().cols(), kN);
    EXPECT_EQ(Matrix(a.h_obs()), history.back()) << "memory changed the fading draws at step " << t;
    for (int j = 0; j < K; ++j) {
      const int s = std::max(t - 1 - j, 0);
      EXPECT_EQ(Matrix(a.h_past().middleRows(j * 4, 4)), history[s]) << "step " << t << ", block " << j;
    }
    const policy::Observation obs = a.observation();
    EXPECT_EQ(Matrix(obs.h_past), Matrix(a.h_past()));
    EXPECT_EQ(Matrix(a.policy_fading().topRows(4)), history.back());
    EXPECT_EQ(Matrix(a.policy_fading().bottomRows(K * 4)), Matrix(a.h_past()));
    a.Step(p);
    b.Step(p);
    EXPECT_EQ(Matrix(a.x()), Matrix(b.x())) << "step " << t;
    EXPECT_EQ(Vector(a.stage_cost()), Vector(b.stage_cost())) << "step " << t;
  }
  EXPECT_EQ(b.observation().h_past.size(), 0);
  EXPECT_EQ(b.policy_fading().rows(), 4);
}

// observation.fading_delay D (docs/channel-models.md, "Outdated fading observations"): the
// observation at step t is the true fading of step t - D (step 0's while t < D) plus step t's
// observation noise. Checked against the true fading and the noise of a run without the delay,
// which must otherwise be the same run (the delay draws nothing, and the packets see the
// current fading).
TEST(FadingDelay, ObservesTheFadingOfDStepsBackWithThisStepsNoise) {
  constexpr int D = 2, kN = 6, kSteps = 10;
  for (const double variance : {0.0, 0.4}) {
    ScenarioSpec delayed = MemoryScenario(0);
    delayed.observation_fading_variance = variance;
    ScenarioSpec current = delayed;
    delayed.fading_delay = D;
    const System sd(delayed), sc(current);
    Environment a(sd, kN), b(sc, kN);
    a.Reset(3, 40, kN);
    b.Reset(3, 40, kN);
    const Matrix p = Matrix::Constant(4, kN, 0.5);
    std::vector<Matrix> fading;  // the true fading, step by step
    for (int t = 0; t < kSteps; ++t) {
      a.Observe();
      b.Observe();
      fading.push_back(Matrix(b.h()));
      ASSERT_EQ(Matrix(a.h()), fading.back()) << "the delay changed the fading at step " << t;
      const Matrix& seen = fading[std::max(t - D, 0)];
      const Matrix noise = Matrix(b.h_obs()) - fading.back();  // step t's noise, times its scale
      if (variance == 0.0) {
        EXPECT_EQ(Matrix(a.h_obs()), seen) << "step " << t;
      } else {
        EXPECT_GT(noise.cwiseAbs().maxCoeff(), 0.01) << "step " << t;
        EXPECT_LT((Matrix(a.h_obs()) - seen - noise).cwiseAbs().maxCoeff(), 1e-12) << "step " << t;
      }
      a.Step(p);
      b.Step(p);
      EXPECT_EQ(Matrix(a.x()), Matrix(b.x())) << "step " << t;
      EXPECT_EQ(Matrix(a.success()), Matrix(b.success())) << "step " << t;
    }
  }
}

// The observed fading of Gauss-Markov fading with correlation rho, D steps late and exact
// otherwise, has correlation rho^(2 D) with the current fading (the lag-D correlation of
// h = |g|^2 / lambda). One step of 20,000 independent episodes; the standard error is the
// jackknife's over 20 blocks of episodes (the fading is not Gaussian, so the normal-theory
// (1 - r^2) / sqrt(n) would not do).
double Correlation(const Eigen::ArrayXd& a, const Eigen::ArrayXd& b) {
  const Eigen::ArrayXd da = a - a.mean(), db = b - b.mean();
  return (da * db).sum() / std::sqrt(da.square().sum() * db.square().sum());
}

TEST(FadingDelay, TheObservedFadingHasTheLagDCorrelationWithTheCurrentOne) {
  constexpr int kEpisodes = 20000, kStep = 12, kBlocks = 20, kBlock = kEpisodes / kBlocks;
  for (const int D : {1, 3}) {
    ScenarioSpec s = MemoryScenario(0, 0.9);
    s.observation_fading_variance = 0.0;
    s.fading_delay = D;
    const System sys(s);
    Environment env(sys, kEpisodes);
    env.Reset(8, 0, kEpisodes);
    const Matrix p = Matrix::Constant(4, kEpisodes, 0.5);
    for (int t = 0; t < kStep; ++t) {
      env.Observe();
      env.Step(p);
    }
    env.Observe();
    const Eigen::ArrayXd h = Matrix(env.h()).row(0).transpose().array();
    const Eigen::ArrayXd o = Matrix(env.h_obs()).row(0).transpose().array();
    const double r = Correlation(h, o);
    std::vector<double> loo(kBlocks);  // leave one block out
    for (int k = 0; k < kBlocks; ++k) {
      Eigen::ArrayXd hk(kEpisodes - kBlock), ok(kEpisodes - kBlock);
      hk << h.head(k * kBlock), h.tail(kEpisodes - (k + 1) * kBlock);
      ok << o.head(k * kBlock), o.tail(kEpisodes - (k + 1) * kBlock);
      loo[k] = Correlation(hk, ok);
    }
    const double mean = std::accumulate(loo.begin(), loo.end(), 0.0) / kBlocks;
    double ss = 0;
    for (double v : loo) ss += (v - mean) * (v - mean);
    const double se = std::sqrt((kBlocks - 1.0) / kBlocks * ss);
    const double expected = std::pow(0.9, 2 * D);
    EXPECT_NEAR(r, expected, 4 * se) << "D = " << D;
    EXPECT_LT(se, 0.01) << "D = " << D;
    std::printf("[ measure  ] fading delay %d: corr(h_obs, h) %.4f, rho^(2D) %.4f, jackknife SE %.4f\n", D, r, expected, se);
  }
}

TEST(FadingDelay, IsRefusedOutsideZeroToEightAndComposesWithMemory) {
  ScenarioSpec s = MemoryScenario(2);
  s.fading_delay = 9;
  EXPECT_THROW(System{s}, InputError);
  s.fading_delay = -1;
  EXPECT_THROW(System{s}, InputError);
  // With memory K = 2 and delay 1: h_past block j is the observation of step t - 1 - j, itself
  // of the fading one step older.
  s.fading_delay = 1;
  s.observation_fading_variance = 0.0;
  const System sys(s);
  Environment env(sys, 3);
  env.Reset(2, 0, 3);
  std::vector<Matrix> fading;
  const Matrix p = Matrix::Constant(4, 3, 0.5);
  for (int t = 0; t < 8; ++t) {
    env.Observe();
    fading.push_back(Matrix(env.h()));
    EXPECT_EQ(Matrix(env.h_obs()), fading[std::max(t - 1, 0)]) << "step " << t;
    for (int j = 0; j < 2; ++j)
      EXPECT_EQ(Matrix(env.h_past().middleRows(j * 4, 4)), fading[std::max(t - 2 - j, 0)]) << "step " << t << ", block " << j;
    env.Step(p);
  }
}

TEST(FadingMemory, ANewEpisodeStartsItsMemoryAfresh) {
  const System sys(MemoryScenario(2));
  Environment env(sys, 3), fresh(sys, 3);
  env.Reset(1, 0, 3);
  const Matrix p = Matrix::Constant(4, 3, 0.5);
  for (int t = 0; t < 5; ++t) {
    env.Observe();
    env.Step(p);
  }
  env.Reset(1, 30, 3);
  fresh.Reset(1, 30, 3);
  env.Observe();
  fresh.Observe();
  EXPECT_EQ(Matrix(env.h_past()), Matrix(fresh.h_past()));
  for (int j = 0; j < 2; ++j) EXPECT_EQ(Matrix(env.h_past().middleRows(j * 4, 4)), Matrix(env.h_obs()));
}

policy::LearnedPolicyConfig DeepSetNet() {
  policy::LearnedPolicyConfig c;
  c.architecture = policy::Architecture::kDeepSet;
  c.hidden = {16, 16};
  return c;
}

TEST(FadingMemory, DeepSetPolicyPermutesWithThePlantsAndTheirHistories) {
  constexpr int K = 2, m = 4, kN = 6;
  const System sys(MemoryScenario(K));
  policy::LearnedPolicy pol(sys.layout(), DeepSetNet());
  pol.Initialize(3);
  // Larger weights than the nearly-equal initial split, so that every input visibly matters.
  pol.set_params(pol.params() * 20.0);
  ASSERT_EQ(pol.feature_dim(), 1 + 1 + 1 + K);  // |x_i| / s, log s, h_i, 2 earlier h_i
  Environment env(sys, kN);
  env.Reset(8, 0, kN);
  const Matrix pw = Matrix::Constant(m, kN, 0.5);
  for (int t = 0; t < 3; ++t) {
    env.Observe();
    env.Step(pw);
  }
  env.Observe();
  const Matrix x = env.x_obs(), h = env.h_obs(), hp = env.h_past();
  Matrix p(m, kN), q(m, kN);
  pol.Allocate(policy::Observation(x, h, hp, 3, 0, 8), p);
  const int perm[m] = {2, 0, 3, 1};  // plant i of the permuted system is plant perm[i]
  Matrix xs(m, kN), hs(m, kN), hps(K * m, kN);
  for (int i = 0; i < m; ++i) {
    xs.row(i) = x.row(perm[i]);
    hs.row(i) = h.row(perm[i]);
    for (int j = 0; j < K; ++j) hps.row(j * m + i) = hp.row(j * m + perm[i]);
  }
  pol.Allocate(policy::Observation(xs, hs, hps, 3, 0, 8), q);
  for (int i = 0; i < m; ++i)
    for (int e = 0; e < kN; ++e) EXPECT_NEAR(q(i, e), p(perm[i], e), 1e-12) << "plant " << i << ", episode " << e;
  // The history is an input: another history gives another allocation.
  Matrix hp2 = hp;
  hp2.row(1) = hp.row(1).array() + 1.5;
  pol.Allocate(policy::Observation(x, h, hp2, 3, 0, 8), q);
  EXPECT_GT((q.row(1) - p.row(1)).cwiseAbs().maxCoeff(), 1e-6);
  // Without the history the policy refuses to guess.
  EXPECT_THROW(pol.Allocate(policy::Observation(x, h, 3, 0, 8), q), std::logic_error);
}

TEST(FadingMemory, CentralAndPerPlantNetworksTakeEveryEarlierObservation) {
  constexpr int K = 1;
  const System sys(MemoryScenario(K));
  policy::LearnedPolicyConfig central, per_plant;
  per_plant.architecture = policy::Architecture::kPerPlant;
  // Central: 4 state entries, log s, 4 current and 4 earlier fading observations.
  EXPECT_EQ(policy::LearnedPolicy(sys.layout(), central).feature_dim(), 4 + 1 + 4 * (1 + K));
  // Per plant: |x_i| / s, log s, h_i and its earlier observation.
  EXPECT_EQ(policy::LearnedPolicy(sys.layout(), per_plant).feature_dim(), 1 + 1 + 1 + K);
}

TrainOptions SmallOptions(int threads) {
  TrainOptions o = ShortTraining(threads);
  o.pretrain_iterations = 10;
  return o;
}

TEST(FadingMemory, TrainingIsBitwiseIdenticalForOneAndTwoThreads) {
  const System sys(MemoryScenario(2));
  for (const policy::Architecture arch : {policy::Architecture::kCentral, policy::Architecture::kDeepSet}) {
    policy::LearnedPolicyConfig c;
    c.architecture = arch;
    c.hidden = {16, 16};
    policy::LearnedPolicy a(sys.layout(), c), b(sys.layout(), c);
    a.Initialize(1);
    b.Initialize(1);
    TrainOptions oa = SmallOptions(1), ob = SmallOptions(2);
    oa.iterations = ob.iterations = 4;
    const auto ha = Trainer(sys, a, oa).Run();
    const auto hb = Trainer(sys, b, ob).Run();
    ASSERT_EQ(a.params().size(), b.params().size());
    EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()))
        << policy::ToString(arch);
    for (std::size_t i = 0; i < ha.size(); ++i) EXPECT_EQ(ha[i].mean_cost, hb[i].mean_cost);
  }
}

TEST(FadingMemory, APolicyWithMemoryLearnsToBeatTheNearEqualSplitItStartsFrom) {
  const System sys(MemoryScenario(1));
  policy::LearnedPolicyConfig c;
  c.hidden = {32, 32};
  policy::LearnedPolicy pol(sys.layout(), c);
  pol.Initialize(2);
  TrainOptions o = SmallOptions(2);
  o.pretrain_iterations = 0;
  const PairedGain g = TrainAndMeasureGain(sys, pol, o, "fading memory 1");
  EXPECT_GT(g.mean, 5.0 * g.se);
}

}  // namespace
}  // namespace wcs::rl

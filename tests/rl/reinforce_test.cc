// The REINFORCE learner: Adam against its closed-form first step, determinism across threads,
// and learning itself: on a small system the trained policy must beat the allocation it started
// from by a margin set by the standard error of the paired test costs.

#include "wcs/rl/reinforce.h"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "wcs/policy/baselines.h"
#include "wcs/rl/adam.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/simulate.h"
#include "small_training.h"

namespace wcs::rl {
namespace {

TEST(Adam, FirstStepMovesEveryCoordinateByTheLearningRateAgainstTheGradientSign) {
  // With m = (1 - b1) g and v = (1 - b2) g^2, the bias-corrected step is g / (|g| + eps).
  Adam adam(3);
  Eigen::VectorXd theta(3), grad(3);
  theta << 1.0, -2.0, 0.5;
  grad << 4.0, -0.01, 1e3;
  const Eigen::VectorXd before = theta;
  adam.Step(theta, grad, 0.1);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(theta[i] - before[i], -0.1 * grad[i] / (std::abs(grad[i]) + 1e-8), 1e-12);
}

TEST(Adam, MinimisesAQuadratic) {
  Adam adam(2);
  Eigen::VectorXd theta(2);
  theta << 3.0, -4.0;
  for (int it = 0; it < 3000; ++it) {
    Eigen::VectorXd g(2);
    g << 2.0 * (theta[0] - 1.0), 20.0 * (theta[1] + 0.5);
    adam.Step(theta, g, 0.01);
  }
  EXPECT_NEAR(theta[0], 1.0, 1e-3);
  EXPECT_NEAR(theta[1], -0.5, 1e-3);
}

policy::LearnedPolicyConfig SmallNet() {
  policy::LearnedPolicyConfig c;
  c.hidden = {32, 32};
  return c;
}

TEST(Trainer, GivesBitwiseIdenticalParametersForOneAndTwoThreads) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy a(sys.layout(), SmallNet()), b(sys.layout(), SmallNet());
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 5;
  oa.pretrain_iterations = ob.pretrain_iterations = 10;
  const auto ha = Trainer(sys, a, oa).Run();
  const auto hb = Trainer(sys, b, ob).Run();
  ASSERT_EQ(a.params().size(), b.params().size());
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
  for (std::size_t i = 0; i < ha.size(); ++i) {
    EXPECT_EQ(ha[i].mean_cost, hb[i].mean_cost);
    EXPECT_EQ(ha[i].grad_norm, hb[i].grad_norm);
  }
}

TEST(Trainer, LearnsToBeatTheNearEqualSplitItStartsFrom) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), SmallNet());
  pol.Initialize(2);
  const PairedGain g = TrainAndMeasureGain(sys, pol, ShortTraining(2), "reinforce");
  EXPECT_GT(g.mean, 5.0 * g.se);
}

policy::LearnedPolicyConfig DeepSetNet() {
  policy::LearnedPolicyConfig c;
  c.architecture = policy::Architecture::kDeepSet;
  c.hidden = {16, 16};
  c.unused_power_logit = true;
  return c;
}

// The deep-set path (no stored activations: the gradient phase runs the forward pass again) is as
// deterministic as the others.
TEST(Trainer, GivesBitwiseIdenticalDeepSetParametersForOneAndTwoThreads) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy a(sys.layout(), DeepSetNet()), b(sys.layout(), DeepSetNet());
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 4;
  oa.pretrain_iterations = ob.pretrain_iterations = 10;
  const auto ha = Trainer(sys, a, oa).Run();
  const auto hb = Trainer(sys, b, ob).Run();
  ASSERT_EQ(a.params().size(), b.params().size());
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
  for (std::size_t i = 0; i < ha.size(); ++i) {
    EXPECT_EQ(ha[i].mean_cost, hb[i].mean_cost);
    EXPECT_EQ(ha[i].grad_norm, hb[i].grad_norm);
    EXPECT_GT(ha[i].grad_norm, 0.0);
  }
}

TEST(Trainer, TrainsADeepSetPolicyToBeatTheNearEqualSplitItStartsFrom) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), DeepSetNet());
  pol.Initialize(2);
  const PairedGain g = TrainAndMeasureGain(sys, pol, ShortTraining(2), "deep set");
  EXPECT_GT(g.mean, 5.0 * g.se);
}

// Projected dual ascent by hand: lambda + eta (P - P_avg), clipped at 0; a non-finite measurement
// (every episode diverged) leaves lambda as it is.
TEST(Trainer, DualUpdateIsProjectedDualAscent) {
  EXPECT_DOUBLE_EQ(Trainer::DualUpdate(0.5, 0.1, 2.0, 1.5), 0.55);
  EXPECT_DOUBLE_EQ(Trainer::DualUpdate(0.5, 0.1, 1.0, 1.5), 0.45);
  EXPECT_EQ(Trainer::DualUpdate(0.02, 0.1, 1.0, 1.5), 0.0);
  EXPECT_EQ(Trainer::DualUpdate(0.0, 0.1, 1.4, 1.5), 0.0);
  EXPECT_EQ(Trainer::DualUpdate(0.3, 0.1, std::nan(""), 1.5), 0.3);
}

// Without the unused-power logit every allocation spends p_max exactly, so the measured power
// is p_max and the dual variable follows lambda_{k+1} = max(0, lambda_k + eta (p_max - P_avg)) by
// hand; with P_avg >= p_max it stays 0 (the constraint is inactive) and training is unchanged.
TEST(Trainer, DualVariableFollowsTheHandComputationAndStaysZeroWhenInactive) {
  const System sys(FourPlantScenario());
  const double p_max = sys.spec().p_max;
  {
    policy::LearnedPolicy pol(sys.layout(), SmallNet());
    pol.Initialize(1);
    TrainOptions o = ShortTraining(2);
    o.iterations = 3;
    o.average_power = 0.4 * p_max;
    o.dual_step = 0.25;
    const auto h = Trainer(sys, pol, o).Run();
    double lambda = 0.0;
    for (const IterationStats& s : h) {
      EXPECT_NEAR(s.mean_power, p_max, 1e-12);
      EXPECT_NEAR(s.dual, lambda, 1e-15);
      lambda = std::max(0.0, lambda + 0.25 * (p_max - 0.4 * p_max));
    }
    EXPECT_GT(h.back().dual, 0.0);
  }
  policy::LearnedPolicy a(sys.layout(), DeepSetNet()), b(sys.layout(), DeepSetNet());
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(1);
  oa.iterations = ob.iterations = 4;
  ob.average_power = p_max;
  ob.dual_step = 1.0;
  const auto ha = Trainer(sys, a, oa).Run();
  const auto hb = Trainer(sys, b, ob).Run();
  for (const IterationStats& s : hb) {
    EXPECT_EQ(s.dual, 0.0);
    EXPECT_LT(s.mean_power, p_max);  // the unused-power logit keeps some back
    EXPECT_GT(s.mean_power, 0.0);
  }
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
}

// The must-show of the primal-dual learner: with a small P_avg (40% of p_max) the trained deep-set
// policy's mean power per step on test episodes is within P_avg up to its 95% interval, while the
// unconstrained one spends more than P_avg (the constraint is active).
TEST(Trainer, PrimalDualTrainingSatisfiesASmallAveragePowerConstraint) {
  const System sys(FourPlantScenario());
  const double p_avg = 0.4 * sys.spec().p_max;
  policy::LearnedPolicy pol(sys.layout(), DeepSetNet()), free(sys.layout(), DeepSetNet());
  pol.Initialize(2);
  free.Initialize(2);
  TrainOptions o = ShortTraining(2);
  o.average_power = p_avg;
  o.dual_step = 0.5;
  const auto h = Trainer(sys, pol, o).Run();
  Trainer(sys, free, ShortTraining(2)).Run();
  SimulationOptions so;
  so.episodes = 2000;
  so.horizon = 20;
  so.seed = 77;
  so.threads = 2;
  const SimulationResult r = Simulate(sys, pol, so), rf = Simulate(sys, free, so);
  const CostSummary s = Summarise(r.power, r.diverged), sf = Summarise(rf.power, rf.diverged);
  std::printf("[ measure  ] P_avg %.3f: mean power %.4f (SE %.4f), unconstrained %.4f; final dual %.3f\n", p_avg, s.mean,
              s.std_error, sf.mean, h.back().dual);
  EXPECT_LE(s.mean - 1.96 * s.std_error, p_avg);
  EXPECT_GT(sf.mean - 1.96 * sf.std_error, p_avg);
  // The dual variable was active on the way (it may return to 0 once the policy spends less).
  double peak = 0.0;
  for (const IterationStats& st : h) peak = std::max(peak, st.dual);
  EXPECT_GT(peak, 0.0);
}

}  // namespace
}  // namespace wcs::rl

namespace wcs::rl {
namespace {

// With channel.channels = 2 < 4 the trainer uses the scheduling head: every rollout obeys the
// channel rule (the environment would throw), the parameters are the same for one and two
// threads, and the trained mean action powers exactly 2 plants.
TEST(Trainer, TrainsTheSchedulingHeadWithFewerChannelsThanPlants) {
  ScenarioSpec spec = FourPlantScenario();
  spec.channels = 2;
  const System sys(spec);
  policy::LearnedPolicy a(sys.layout(), SmallNet()), b(sys.layout(), SmallNet());
  ASSERT_NE(a.scheduling_head(), nullptr);
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 4;
  oa.pretrain_iterations = ob.pretrain_iterations = 10;
  const auto ha = Trainer(sys, a, oa).Run();
  Trainer(sys, b, ob).Run();
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
  for (const IterationStats& s : ha) EXPECT_TRUE(std::isfinite(s.grad_norm) && s.grad_norm > 0);
  Matrix x = Matrix::Random(4, 7), h = Matrix::Random(4, 7).cwiseAbs(), p(4, 7);
  a.Allocate(x, h, p);
  for (int e = 0; e < 7; ++e) {
    EXPECT_EQ((p.col(e).array() > 0).count(), 2);
    EXPECT_NEAR(p.col(e).sum(), spec.p_max, 1e-12);
  }
  // Without channels the Gaussian-softmax head as before.
  EXPECT_EQ(policy::LearnedPolicy(System(FourPlantScenario()).layout(), SmallNet()).scheduling_head(), nullptr);
}

}  // namespace
}  // namespace wcs::rl

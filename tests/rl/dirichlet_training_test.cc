// REINFORCE and actor-critic with the Dirichlet head (learner.policy.head = dirichlet): results
// identical for any thread count, learning itself (the trained policy beats the one it started
// from on a paired interval of common random numbers), every architecture, and PPO refused.

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "wcs/rl/simulate.h"

namespace wcs::rl {
namespace {

ScenarioSpec SmallScenario() {
  // Four scalar plants of very different instability sharing a small budget (as reinforce_test).
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy);
  s.plants.clear();
  const double alphas[] = {0.2, 0.5, 1.5, 2.5};
  for (int i = 0; i < 4; ++i) s.plants.push_back(PaperPlant("p" + std::to_string(i + 1), alphas[i]));
  s.p_max = 1.5;
  s.train_episodes = 100;
  s.train_horizon = 20;
  s.test_horizon = 20;
  return s;
}

TrainOptions SmallOptions(int threads) {
  TrainOptions o;
  o.iterations = 60;
  o.seed = 5;
  o.threads = threads;
  o.learning_rate = 3e-3;
  o.final_learning_rate = 3e-4;
  o.pretrain_iterations = 0;
  return o;
}

policy::LearnedPolicyConfig DirichletNet(policy::Architecture a = policy::Architecture::kCentral) {
  policy::LearnedPolicyConfig c;
  c.architecture = a;
  c.hidden = {32, 32};
  c.head = policy::PolicyHead::kDirichlet;
  return c;
}

void ExpectSameRun(const System& sys, const policy::LearnedPolicyConfig& cfg, TrainOptions oa, TrainOptions ob) {
  policy::LearnedPolicy a(sys.layout(), cfg), b(sys.layout(), cfg);
  a.Initialize(1);
  b.Initialize(1);
  const auto ha = Trainer(sys, a, oa).Run();
  const auto hb = Trainer(sys, b, ob).Run();
  ASSERT_EQ(a.params().size(), b.params().size());
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
  ASSERT_EQ(ha.size(), hb.size());
  for (std::size_t i = 0; i < ha.size(); ++i) {
    EXPECT_EQ(ha[i].mean_cost, hb[i].mean_cost);
    EXPECT_EQ(ha[i].grad_norm, hb[i].grad_norm);
    EXPECT_GT(ha[i].grad_norm, 0.0);
    EXPECT_EQ(ha[i].skipped, 0);
  }
}

TEST(DirichletTrainer, GivesBitwiseIdenticalParametersForOneAndTwoThreads) {
  const System sys(SmallScenario());
  TrainOptions oa = SmallOptions(1), ob = SmallOptions(2);
  oa.iterations = ob.iterations = 4;
  oa.pretrain_iterations = ob.pretrain_iterations = 10;  // the Dirichlet-mean pre-training too
  ExpectSameRun(sys, DirichletNet(), oa, ob);
}

TEST(DirichletTrainer, RunsWithThePerPlantAndDeepSetArchitecturesAndActorCritic) {
  const System sys(SmallScenario());
  TrainOptions oa = SmallOptions(1), ob = SmallOptions(2);
  oa.iterations = ob.iterations = 3;
  ExpectSameRun(sys, DirichletNet(policy::Architecture::kPerPlant), oa, ob);
  policy::LearnedPolicyConfig ds = DirichletNet(policy::Architecture::kDeepSet);
  ds.hidden = {16, 16};
  ds.unused_power_logit = true;
  ExpectSameRun(sys, ds, oa, ob);
  oa.ac.algorithm = ob.ac.algorithm = Algorithm::kActorCritic;
  ExpectSameRun(sys, DirichletNet(), oa, ob);
}

TEST(DirichletTrainer, RefusesPpo) {
  const System sys(SmallScenario());
  policy::LearnedPolicy pol(sys.layout(), DirichletNet());
  TrainOptions o = SmallOptions(1);
  o.ac.algorithm = Algorithm::kPpo;
  EXPECT_THROW(Trainer(sys, pol, o), InputError);
}

TEST(DirichletTrainer, LearnsToBeatThePolicyItStartsFrom) {
  const System sys(SmallScenario());
  policy::LearnedPolicy pol(sys.layout(), DirichletNet());
  pol.Initialize(2);
  Trainer trainer(sys, pol, SmallOptions(2));
  trainer.Prepare();
  SimulationOptions so;
  so.episodes = 2000;
  so.horizon = 20;
  so.seed = 77;
  so.threads = 2;
  const SimulationResult before = Simulate(sys, pol, so);  // initial network: alpha nearly equal
  for (int k = 0; k < trainer.options().iterations; ++k) trainer.Iterate(k);
  const SimulationResult after = Simulate(sys, pol, so);
  // Paired differences on common random numbers: the 95% interval must exclude 0 (we demand 3 SE).
  const Vector d = before.cost - after.cost;
  const double mean = d.mean();
  const double se = std::sqrt((d.array() - mean).square().sum() / (d.size() - 1) / d.size());
  std::printf("[ measure  ] dirichlet: mean test cost before %.2f, after %.2f (paired SE %.2f)\n", before.cost.mean(),
              after.cost.mean(), se);
  EXPECT_GT(mean, 3.0 * se);
}

}  // namespace
}  // namespace wcs::rl

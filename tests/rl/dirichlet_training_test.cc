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
#include "small_training.h"

namespace wcs::rl {
namespace {

policy::LearnedPolicyConfig DirichletNet(policy::Architecture a = policy::Architecture::kCentral) {
  policy::LearnedPolicyConfig c;
  c.architecture = a;
  c.hidden = {32, 32};
  c.head = policy::PolicyHead::kDirichlet;
  return c;
}

TEST(DirichletTrainer, GivesBitwiseIdenticalParametersForOneAndTwoThreads) {
  const System sys(FourPlantScenario());
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 4;
  oa.pretrain_iterations = ob.pretrain_iterations = 10;  // the Dirichlet-mean pre-training too
  ExpectSameRun(sys, DirichletNet(), oa, ob);
}

TEST(DirichletTrainer, RunsWithThePerPlantAndDeepSetArchitecturesAndActorCritic) {
  const System sys(FourPlantScenario());
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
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
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), DirichletNet());
  TrainOptions o = ShortTraining(1);
  o.ac.algorithm = Algorithm::kPpo;
  EXPECT_THROW(Trainer(sys, pol, o), InputError);
}

TEST(DirichletTrainer, LearnsToBeatThePolicyItStartsFrom) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), DirichletNet());
  pol.Initialize(2);
  const PairedGain g = TrainAndMeasureGain(sys, pol, ShortTraining(2), "dirichlet");
  EXPECT_GT(g.mean, 3.0 * g.se);
}

}  // namespace
}  // namespace wcs::rl

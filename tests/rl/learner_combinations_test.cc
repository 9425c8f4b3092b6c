// The learner's options combined: actor-critic and PPO with the deep-set architecture,
// actor-critic with the scheduling head (channel.channels < m) and with fading memory, and the
// Dirichlet head with the deep-set architecture and fading memory. Each
// combination gives bitwise identical parameters for one and two threads, and learns: the trained
// policy beats the near-equal split it starts from by five standard errors of the paired test
// costs (common random numbers).

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "wcs/policy/learned_policy.h"
#include "wcs/rl/critic.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "wcs/rl/simulate.h"
#include "small_training.h"

namespace wcs::rl {
namespace {

struct Combination {
  std::string name;
  Algorithm algorithm;
  policy::Architecture architecture;
  int channels;       // channel.channels (0: every plant may transmit)
  int fading_memory;  // observation.fading_memory
  policy::PolicyHead head = policy::PolicyHead::kGaussianSoftmax;
};

ScenarioSpec Scenario(const Combination& c) {
  ScenarioSpec s = FourPlantScenario();
  s.channels = c.channels;
  s.fading_memory = c.fading_memory;
  if (c.fading_memory > 0) {
    s.channel.fading = channel::FadingModel::kGaussMarkov;
    s.channel.correlation.assign(4, 0.9);
  }
  return s;
}

TrainOptions Options(const Combination& c, int threads) {
  TrainOptions o = ShortTraining(threads);
  o.iterations = 40;
  o.ac.algorithm = c.algorithm;
  o.ac.critic_hidden = {32, 32};
  return o;
}

policy::LearnedPolicyConfig Net(const Combination& c) {
  policy::LearnedPolicyConfig n;
  n.architecture = c.architecture;
  n.head = c.head;
  n.hidden = c.architecture == policy::Architecture::kDeepSet ? std::vector<int>{16, 16} : std::vector<int>{32, 32};
  return n;
}

class LearnerCombination : public ::testing::TestWithParam<Combination> {};

TEST_P(LearnerCombination, GivesBitwiseIdenticalParametersForOneAndTwoThreads) {
  const Combination& c = GetParam();
  const System sys(Scenario(c));
  policy::LearnedPolicy a(sys.layout(), Net(c)), b(sys.layout(), Net(c));
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions oa = Options(c, 1), ob = Options(c, 2);
  oa.iterations = ob.iterations = 4;
  oa.episodes = ob.episodes = 120;  // several rollout chunks
  Trainer ta(sys, a, oa), tb(sys, b, ob);
  const auto ha = ta.Run();
  const auto hb = tb.Run();
  ASSERT_EQ(a.params().size(), b.params().size());
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
  ASSERT_NE(ta.critic(), nullptr);
  EXPECT_EQ(0, std::memcmp(ta.critic()->params().data(), tb.critic()->params().data(),
                           sizeof(double) * ta.critic()->num_params()));
  for (std::size_t i = 0; i < ha.size(); ++i) {
    EXPECT_EQ(ha[i].grad_norm, hb[i].grad_norm);
    EXPECT_TRUE(std::isfinite(ha[i].grad_norm) && ha[i].grad_norm > 0) << "iteration " << i;
  }
}

TEST_P(LearnerCombination, LearnsToBeatTheNearEqualSplitItStartsFrom) {
  const Combination& c = GetParam();
  const System sys(Scenario(c));
  policy::LearnedPolicy pol(sys.layout(), Net(c));
  pol.Initialize(2);
  const PairedGain g = TrainAndMeasureGain(sys, pol, Options(c, 2), c.name);
  EXPECT_GT(g.mean, 5.0 * g.se);
}

INSTANTIATE_TEST_SUITE_P(
    Options, LearnerCombination,
    ::testing::Values(Combination{"PpoDeepSet", Algorithm::kPpo, policy::Architecture::kDeepSet, 0, 0},
                      Combination{"ActorCriticDeepSet", Algorithm::kActorCritic, policy::Architecture::kDeepSet, 0, 0},
                      Combination{"ActorCriticScheduling", Algorithm::kActorCritic, policy::Architecture::kCentral, 2, 0},
                      Combination{"ActorCriticFadingMemory", Algorithm::kActorCritic, policy::Architecture::kCentral, 0, 2},
                      Combination{"PpoPerPlantFadingMemory", Algorithm::kPpo, policy::Architecture::kPerPlant, 0, 1},
                      Combination{"ActorCriticDirichletDeepSetFadingMemory", Algorithm::kActorCritic,
                                  policy::Architecture::kDeepSet, 0, 1, policy::PolicyHead::kDirichlet}),
    [](const ::testing::TestParamInfo<Combination>& i) { return i.param.name; });

}  // namespace
}  // namespace wcs::rl

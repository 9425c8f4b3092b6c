// Training with the water-filling head (learner.policy.head = water-fill; the head itself:
// tests/policy/water_fill_head_test.cc): results identical for any thread count with every
// architecture and learner, learning itself (the trained policy beats the one it started from on
// a paired interval of common random numbers), the learner section, and the policy file (the
// head and the exploration std kept; a loaded policy allocates as the trained one).

#include <cstdio>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "policy_file_round_trip.h"
#include "small_training.h"

namespace wcs::rl {
namespace {

policy::LearnedPolicyConfig WaterFillNet(policy::Architecture a = policy::Architecture::kCentral) {
  policy::LearnedPolicyConfig c;
  c.architecture = a;
  c.hidden = {32, 32};
  c.head = policy::PolicyHead::kWaterFill;
  return c;
}

TEST(WaterFillTrainer, GivesBitwiseIdenticalParametersForOneAndTwoThreads) {
  const System sys(FourPlantScenario());
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 4;
  oa.pretrain_iterations = ob.pretrain_iterations = 10;
  ExpectSameRun(sys, WaterFillNet(), oa, ob);
  ExpectSameRun(sys, WaterFillNet(policy::Architecture::kPerPlant), oa, ob);
  policy::LearnedPolicyConfig ds = WaterFillNet(policy::Architecture::kDeepSet);
  ds.hidden = {16, 16};
  ExpectSameRun(sys, ds, oa, ob);
  oa.ac.algorithm = ob.ac.algorithm = Algorithm::kActorCritic;
  ExpectSameRun(sys, WaterFillNet(), oa, ob);
  oa.ac.algorithm = ob.ac.algorithm = Algorithm::kPpo;
  ExpectSameRun(sys, WaterFillNet(), oa, ob);
}

// The head changes where the power goes, so the same network and random numbers must train
// differently from the Gaussian-softmax head (the rollouts use the water-filling).
TEST(WaterFillTrainer, TrainsDifferentlyFromTheSoftmaxHeadOnTheSameRandomNumbers) {
  const System sys(FourPlantScenario());
  TrainOptions o = ShortTraining(2);
  o.iterations = 2;
  policy::LearnedPolicyConfig soft = WaterFillNet();
  soft.head = policy::PolicyHead::kGaussianSoftmax;
  policy::LearnedPolicy a(sys.layout(), WaterFillNet()), b(sys.layout(), soft);
  a.Initialize(1);
  b.Initialize(1);
  ASSERT_EQ(a.params(), b.params());
  const auto ha = Trainer(sys, a, o).Run();
  const auto hb = Trainer(sys, b, o).Run();
  EXPECT_NE(ha[0].mean_cost, hb[0].mean_cost);
}

TEST(WaterFillTrainer, LearnsToBeatThePolicyItStartsFrom) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), WaterFillNet(policy::Architecture::kPerPlant));
  pol.Initialize(2);
  const PairedGain g = TrainAndMeasureGain(sys, pol, ShortTraining(2), "water-fill");
  EXPECT_GT(g.mean, 3.0 * g.se);
}

TEST(WaterFillTrainer, LearnerSectionAndPolicyFileKeepTheHead) {
  const std::string clean = std::string(WCS_SOURCE_DIR) + "/scenarios/paper-clean.yaml";
  const auto on = formats::ParseLearner(formats::LoadScenario(clean, {"learner.policy.head=water-fill"}), TunedLearner());
  EXPECT_EQ(on.policy.head, policy::PolicyHead::kWaterFill);
  EXPECT_NE(formats::LearnerYaml(on).find("    head: water-fill\n"), std::string::npos);
  try {
    formats::ParseLearner(
        formats::LoadScenario(clean, {"learner.policy.head=water-fill", "learner.policy.architecture=central",
                                      "learner.policy.unused_power_logit=true"}),
        TunedLearner());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("learner.policy.unused_power_logit"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected false with policy.head = water-fill"), std::string::npos) << e.what();
  }

  const ScenarioSpec spec = PaperScenario(PaperExperiment::kClean, 4);
  const System sys(spec);
  policy::LearnedPolicy pol(sys.layout(), WaterFillNet(policy::Architecture::kPerPlant));
  pol.Initialize(3);
  TrainOptions o = ShortTraining(2);
  o.horizon = 5;
  o.iterations = 3;
  Trainer(sys, pol, o).Run();
  formats::PolicyFileInfo info = TestPolicyInfo(spec, o.iterations);
  info.exploration_std = 0.2;
  formats::PolicyFileInfo loaded_info;
  const auto loaded =
      ExpectPolicyFileRoundTrip(pol, sys, info, "water_fill_policy.json", "\"head\": \"water-fill\"", &loaded_info);
  ASSERT_NE(loaded, nullptr);
  EXPECT_TRUE(loaded->water_fill());
  EXPECT_NE(formats::PolicyJson(pol, info).find("\"exploration_std\": 0.2"), std::string::npos);
  EXPECT_EQ(loaded_info.exploration_std, 0.2);
  Matrix X = Matrix::Constant(4, 2, 1.5), H = Matrix::Constant(4, 2, 0.7), P(4, 2);
  X(2, 1) = -3.0;
  pol.Allocate(policy::Observation(X, H, 0), P);
  EXPECT_NEAR(P.colwise().sum().maxCoeff(), spec.p_max, 1e-12);
}

}  // namespace
}  // namespace wcs::rl

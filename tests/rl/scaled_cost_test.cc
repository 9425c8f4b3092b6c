// learner.returns = scaled-cost: the cost-to-go divided by the state scale of the decision
// (ReturnKind::kScaledCost). The trained policy beats the one it started from on a paired
// interval of common random numbers, the parameters are identical for any thread count, and the
// learners with a critic refuse it (in the library and on the command line, exit 2).

#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/rl/reinforce.h"
#include "small_training.h"
#include "tests/support/test_support.h"

namespace wcs::rl {
namespace {

using testing::CommandResult;
using testing::RunWcs;
using testing::SourcePath;
using testing::TempDir;

policy::LearnedPolicyConfig SmallNet() {
  policy::LearnedPolicyConfig c;
  c.hidden = {32, 32};
  return c;
}

TEST(ScaledCostReturns, TrainingBeatsTheNearEqualSplitItStartsFromOnPairedEpisodes) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), SmallNet());
  pol.Initialize(3);
  TrainOptions o = ShortTraining(2);
  o.returns = ReturnKind::kScaledCost;
  const PairedGain g = TrainAndMeasureGain(sys, pol, o, "scaled-cost REINFORCE");
  EXPECT_GT(g.mean, 5 * g.se);
}

TEST(ScaledCostReturns, GivesBitwiseIdenticalParametersForOneAndTwoThreads) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy a(sys.layout(), SmallNet()), b(sys.layout(), SmallNet());
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 5;
  oa.returns = ob.returns = ReturnKind::kScaledCost;
  const auto ha = Trainer(sys, a, oa).Run();
  const auto hb = Trainer(sys, b, ob).Run();
  ASSERT_EQ(a.params().size(), b.params().size());
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
  ASSERT_EQ(ha.size(), hb.size());
  for (std::size_t i = 0; i < ha.size(); ++i) {
    EXPECT_EQ(ha[i].grad_norm, hb[i].grad_norm);
    EXPECT_GT(ha[i].grad_norm, 0.0);
  }
  // It is another signal than log-cost: the same run with log-cost returns ends elsewhere.
  policy::LearnedPolicy c(sys.layout(), SmallNet());
  c.Initialize(1);
  TrainOptions oc = oa;
  oc.returns = ReturnKind::kLogCost;
  Trainer(sys, c, oc).Run();
  EXPECT_NE(0, std::memcmp(a.params().data(), c.params().data(), sizeof(double) * a.params().size()));
}

TEST(ScaledCostReturns, LearnersWithACriticRefuseIt) {
  for (const Algorithm alg : {Algorithm::kActorCritic, Algorithm::kPpo}) {
    TrainOptions o;
    o.returns = ReturnKind::kScaledCost;
    o.ac.algorithm = alg;
    EXPECT_THROW(o.Validate(), InputError) << ToString(alg);
  }
  const std::string scenario = "'" + SourcePath("scenarios/paper-noisy.yaml") + "'";
  TempDir tmp;
  const CommandResult r = RunWcs("train " + scenario + " --iterations 1 --quiet --out '" + tmp / "out" +
                                 "' --set learner.returns=scaled-cost --set learner.algorithm=ppo");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("learner.returns: expected learner.returns = cost or log-cost with learner.algorithm = ppo"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  EXPECT_FALSE(std::filesystem::exists(tmp / "out"));
}

}  // namespace
}  // namespace wcs::rl

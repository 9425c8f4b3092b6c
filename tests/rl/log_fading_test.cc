// learner.policy.log_fading (docs/training.md): every observed fading enters the network as
// ln(max(h_obs, kLogFadingFloor)) (the features themselves: tests/policy/learned_policy_test.cc).
// Checked here along the training path: the pre-training normalisation of the fading rows against
// the closed form for Exp(1) fading (ln h has mean -Euler's gamma and standard deviation
// pi / sqrt(6)), within its standard error; the learner section and the policy file keep the
// option, and a loaded policy allocates as the trained one. The same for learner.policy.log_state.

#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "wcs/studies/training.h"
#include "policy_file_round_trip.h"
#include "small_training.h"

namespace wcs::rl {
namespace {

// dp2 observes Exp(1) fading exactly; the pre-training rollouts' fadings do not depend on the
// policy, so the fitted offset and scale of each fading row are the sample mean and standard
// deviation of n i.i.d. ln h: mean -0.5772..., sd pi / sqrt(6) = 1.2825. Tolerance: 5 standard
// errors (of the mean: sd / sqrt(n); of the sd: about sd sqrt((kurtosis - 1) / (4 n)), ln h's
// excess kurtosis being 2.4).
TEST(LogFading, PreTrainingNormalisationMatchesTheLogOfExponentialFading) {
  const std::string dp2 = std::string(WCS_SOURCE_DIR) + "/scenarios/dp2.yaml";
  const System sys = formats::BuildSystem(formats::LoadScenario(dp2));
  policy::LearnedPolicyConfig c;
  c.hidden = {8};
  c.log_fading = true;
  policy::LearnedPolicy pol(sys.layout(), c);
  pol.Initialize(2);
  TrainOptions o = ShortTraining(2);
  o.horizon = 10;
  o.episodes = 400;
  o.iterations = 1;
  Trainer t(sys, pol, o);
  t.Prepare();
  const double n = 400 * 10, gamma = 0.5772156649015329, sd = M_PI / std::sqrt(6.0);
  const double se_mean = sd / std::sqrt(n), se_sd = sd * std::sqrt((2.4 + 3.0 - 1.0) / (4.0 * n));
  for (int i = 0; i < 2; ++i) {
    const int row = pol.feature_dim() - 2 + i;
    EXPECT_NEAR(pol.normalisation_offset()[row], -gamma, 5 * se_mean) << "plant " << i;
    EXPECT_NEAR(pol.normalisation_scale()[row], sd, 5 * se_sd) << "plant " << i;
  }
}

TEST(LogFading, LearnerSectionPolicyFileAndTrainingKeepIt) {
  const std::string dp2 = std::string(WCS_SOURCE_DIR) + "/scenarios/dp2.yaml";
  const auto on = formats::ParseLearner(formats::LoadScenario(dp2, {"learner.policy.log_fading=true"}), TunedLearner());
  EXPECT_TRUE(on.policy.log_fading);
  EXPECT_NE(formats::LearnerYaml(on).find("    log_fading: true\n"), std::string::npos);
  const auto off = formats::ParseLearner(formats::LoadScenario(dp2, {"learner.policy.log_fading=false"}), TunedLearner());
  EXPECT_FALSE(off.policy.log_fading);
  EXPECT_EQ(formats::LearnerYaml(off).find("log_fading"), std::string::npos);  // sections as before
  try {
    formats::ParseLearner(formats::LoadScenario(dp2, {"learner.policy.log_fading=2"}), TunedLearner());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("learner.policy.log_fading: expected true or false"), std::string::npos) << e.what();
  }

  const ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy, 4);
  const System sys(spec);
  policy::LearnedPolicyConfig c;
  c.hidden = {8, 8};
  c.log_fading = true;
  policy::LearnedPolicy pol(sys.layout(), c);
  pol.Initialize(3);
  const Vector before = pol.params();
  TrainOptions o = ShortTraining(2);
  o.horizon = 10;
  o.iterations = 3;
  Trainer(sys, pol, o).Run();
  EXPECT_TRUE(pol.params().allFinite());
  EXPECT_GT((pol.params() - before).cwiseAbs().maxCoeff(), 0.0);
  const formats::PolicyFileInfo info = TestPolicyInfo(spec, o.iterations);
  const auto loaded = ExpectPolicyFileRoundTrip(pol, sys, info, "log_fading_policy.json", "\"log_fading\": true");
  ASSERT_NE(loaded, nullptr);
  EXPECT_TRUE(loaded->config().log_fading);
  // Without the key (a file of an earlier version) the fading enters as it is.
  policy::LearnedPolicyConfig raw = c;
  raw.log_fading = false;
  policy::LearnedPolicy plain(sys.layout(), raw);
  plain.Initialize(3);
  EXPECT_EQ(formats::PolicyJson(plain, info).find("log_fading"), std::string::npos);
}

// learner.policy.log_state (the features: tests/policy/learned_policy_test.cc): the learner
// section and the policy file keep it, and a loaded policy allocates as the trained one.
TEST(LogState, LearnerSectionPolicyFileAndTrainingKeepIt) {
  const std::string clean = std::string(WCS_SOURCE_DIR) + "/scenarios/paper-clean.yaml";
  const auto on = formats::ParseLearner(formats::LoadScenario(clean, {"learner.policy.log_state=true"}), TunedLearner());
  EXPECT_TRUE(on.policy.log_state);
  EXPECT_NE(formats::LearnerYaml(on).find("    log_state: true\n"), std::string::npos);
  const auto off = formats::ParseLearner(formats::LoadScenario(clean, {"learner.policy.log_state=false"}), TunedLearner());
  EXPECT_FALSE(off.policy.log_state);
  EXPECT_EQ(formats::LearnerYaml(off).find("log_state"), std::string::npos);
  try {
    formats::ParseLearner(formats::LoadScenario(clean, {"learner.policy.log_state=2"}), TunedLearner());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("learner.policy.log_state: expected true or false"), std::string::npos) << e.what();
  }

  const ScenarioSpec spec = PaperScenario(PaperExperiment::kClean, 4);
  const System sys(spec);
  policy::LearnedPolicyConfig c;
  c.architecture = policy::Architecture::kPerPlant;
  c.hidden = {8, 8};
  c.log_state = true;
  c.head = policy::PolicyHead::kWaterFill;
  policy::LearnedPolicy pol(sys.layout(), c);
  pol.Initialize(3);
  TrainOptions o = ShortTraining(2);
  o.horizon = 5;
  o.iterations = 3;
  o.pretrain_iterations = 5;
  Trainer(sys, pol, o).Run();
  EXPECT_TRUE(pol.params().allFinite());
  const formats::PolicyFileInfo info = TestPolicyInfo(spec, o.iterations);
  const auto loaded = ExpectPolicyFileRoundTrip(pol, sys, info, "log_state_policy.json", "\"log_state\": true");
  ASSERT_NE(loaded, nullptr);
  EXPECT_TRUE(loaded->config().log_state);
  c.log_state = false;
  policy::LearnedPolicy plain(sys.layout(), c);
  plain.Initialize(3);
  EXPECT_EQ(formats::PolicyJson(plain, info).find("log_state"), std::string::npos);
}

}  // namespace
}  // namespace wcs::rl

// learner.policy.time_input (docs/training.md): the policy also sees the fraction of the training
// horizon still to go, (T - t) / T. Checked here along the training path: the learner section
// reads and writes it and the train job sets the policy's horizon to the resolved training
// horizon (dp2: the test horizon, 40); the trainer refuses a policy of another horizon; the
// pre-training data carry the feature (the fitted normalisation of the last feature is the mean
// and standard deviation of (T - t) / T over t = 0..T-1, in closed form); REINFORCE and PPO
// train with it; a policy file keeps the horizon and the loaded policy allocates as the trained
// one at every step.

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
#include "small_training.h"

namespace wcs::rl {
namespace {

policy::LearnedPolicyConfig Timed(int horizon) {
  policy::LearnedPolicyConfig c;
  c.hidden = {8, 8};
  c.time_input = true;
  c.time_horizon = horizon;
  return c;
}

TEST(TimeInput, LearnerSectionAndTrainJobSetTheTrainingHorizon) {
  studies::TrainJob job;
  const std::string dp2 = std::string(WCS_SOURCE_DIR) + "/scenarios/dp2.yaml";
  EXPECT_FALSE(formats::ParseLearner(formats::LoadScenario(dp2, {"learner.policy.time_input=false"}), TunedLearner())
                   .policy.time_input);
  job.scenario = formats::LoadScenario(dp2);  // its learner section sets the time input
  job.learner = formats::ParseLearner(job.scenario, TunedLearner());
  EXPECT_TRUE(job.learner.policy.time_input);
  EXPECT_EQ(job.learner.policy.time_horizon, 0);  // not known before the horizon is resolved
  EXPECT_NE(formats::LearnerYaml(job.learner).find("    time_input: true\n"), std::string::npos);
  job.learner.train.iterations = 2;
  job.learner.train.pretrain_iterations = 0;
  job.learner.train.episodes = 20;
  job.learner.train.threads = 1;
  const studies::TrainResult r = studies::RunTrainJob(job, {});
  EXPECT_TRUE(r.policy->config().time_input);
  EXPECT_EQ(r.policy->config().time_horizon, 40);  // dp2's test horizon, the tuned default
  try {
    job.scenario = formats::LoadScenario(dp2, {"learner.policy.time_input=3"});
    formats::ParseLearner(job.scenario, TunedLearner());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("learner.policy.time_input: expected true or false"), std::string::npos) << e.what();
  }
}

TEST(TimeInput, TrainerRefusesAPolicyOfAnotherHorizon) {
  const System sys(PaperScenario(PaperExperiment::kNoisy, 4));
  policy::LearnedPolicy pol(sys.layout(), Timed(7));
  pol.Initialize(1);
  TrainOptions o = ShortTraining(1);
  o.horizon = 10;
  try {
    Trainer t(sys, pol, o);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("policy.time_input: expected the policy's time horizon to be the training horizon 10, got 7"),
              std::string::npos)
        << e.what();
  }
}

// The fitted normalisation of the time feature: over N episodes of T steps, (T - t) / T takes each
// of the values T/T, ..., 1/T N times: mean (T + 1) / (2T), sample variance
// N sum_t (v_t - mean)^2 / (N T - 1) with sum_t (v_t - mean)^2 = (T^2 - 1) / (12 T).
TEST(TimeInput, PreTrainingDataCarryTheTimeToGo) {
  for (policy::Architecture a : {policy::Architecture::kCentral, policy::Architecture::kPerPlant}) {
    const System sys(PaperScenario(PaperExperiment::kNoisy, 4));
    policy::LearnedPolicyConfig c = Timed(10);
    c.architecture = a;
    policy::LearnedPolicy pol(sys.layout(), c);
    pol.Initialize(2);
    TrainOptions o = ShortTraining(2);
    o.horizon = 10;
    o.episodes = 50;
    o.iterations = 1;
    Trainer t(sys, pol, o);
    t.Prepare();
    const double T = 10, n = (a == policy::Architecture::kPerPlant ? 4 : 1) * 50 * T;
    const double mean = (T + 1) / (2 * T), var = (n / T) * ((T * T - 1) / (12 * T)) / (n - 1);
    EXPECT_NEAR(pol.normalisation_offset()[pol.feature_dim() - 1], mean, 1e-12);
    EXPECT_NEAR(pol.normalisation_scale()[pol.feature_dim() - 1], std::sqrt(var), 1e-12);
  }
}

// REINFORCE and PPO (which re-evaluates the stored observations) train with the time input, and a
// policy file keeps it: the loaded policy allocates as the trained one at steps 0, 5 and 9.
TEST(TimeInput, TrainsWithReinforceAndPpoAndThePolicyFileKeepsTheHorizon) {
  const ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy, 4);
  const System sys(spec);
  for (Algorithm alg : {Algorithm::kReinforce, Algorithm::kPpo}) {
    policy::LearnedPolicy pol(sys.layout(), Timed(10));
    pol.Initialize(3);
    const Vector before = pol.params();
    TrainOptions o = ShortTraining(2);
    o.horizon = 10;
    o.iterations = 3;
    o.ac.algorithm = alg;
    Trainer(sys, pol, o).Run();
    EXPECT_TRUE(pol.params().allFinite());
    EXPECT_GT((pol.params() - before).cwiseAbs().maxCoeff(), 0.0);
    formats::PolicyFileInfo info;
    info.scenario_name = spec.name;
    info.scenario_hash = formats::ScenarioHash(spec);
    info.seed = 3;
    info.iterations = o.iterations;
    const std::string text = formats::PolicyJson(pol, info);
    EXPECT_NE(text.find("\"time_horizon\": 10"), std::string::npos);
    const std::string path = ::testing::TempDir() + "/time_input_policy.json";
    {
      std::FILE* f = std::fopen(path.c_str(), "w");
      ASSERT_NE(f, nullptr);
      std::fputs(text.c_str(), f);
      std::fclose(f);
    }
    const auto loaded = formats::LoadPolicy(path, sys, /*allow_other_scenario=*/false);
    EXPECT_TRUE(loaded->config().time_input);
    EXPECT_EQ(loaded->config().time_horizon, 10);
    Matrix X(4, 3), H(4, 3);
    X << 1, -2, 3, 0.5, 4, -1, 2, 2, 0.1, -3, 1, 5;
    H << 0.2, 1.5, 0.7, 2.0, 0.3, 1.1, 0.9, 0.4, 2.2, 1.3, 0.6, 0.8;
    for (int t : {0, 5, 9}) {
      Matrix P(4, 3), Q(4, 3);
      pol.Allocate(policy::Observation(X, H, t), P);
      loaded->Allocate(policy::Observation(X, H, t), Q);
      EXPECT_EQ(P, Q);
    }
  }
}

}  // namespace
}  // namespace wcs::rl

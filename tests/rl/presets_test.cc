// rl::PaperScenario and the learner presets against the scenario files that hold the same
// constants: scenarios/paper-clean.yaml and scenarios/paper-noisy.yaml loaded with
// formats::LoadScenario must give the C++ scenarios field by field, and their `learner:` sections
// over the tuned preset must give rl::PaperTunedLearner.

#include "wcs/rl/presets.h"

#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/plants/plant.h"

namespace wcs::rl {

// Readable parameter names in test output (found by argument-dependent lookup).
void PrintTo(PaperExperiment e, std::ostream* os) { *os << ToString(e); }

namespace {

using wcs::testing::SourcePath;

std::string ScenarioPath(PaperExperiment e) { return SourcePath(std::string("scenarios/") + ToString(e) + ".yaml"); }

// Exact equality of two matrices, shapes included (the file's numbers are written exactly).
void ExpectSameMatrix(const Matrix& a, const Matrix& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_EQ(a.data()[i], b.data()[i]) << what << " entry " << i;
}

void ExpectSamePlant(const PlantSpec& a, const PlantSpec& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_TRUE(a.plant && b.plant) << a.name;
  EXPECT_EQ(a.plant->model(), b.plant->model()) << a.name;
  const auto* sa = dynamic_cast<const plants::ScalarPlant*>(a.plant.get());
  const auto* sb = dynamic_cast<const plants::ScalarPlant*>(b.plant.get());
  ASSERT_TRUE(sa && sb) << a.name << ": expected scalar plants";
  EXPECT_EQ(sa->alpha(), sb->alpha()) << a.name;
  EXPECT_EQ(sa->beta(), sb->beta()) << a.name;
  ExpectSameMatrix(a.controller_Q, b.controller_Q, a.name + " controller_Q");
  ExpectSameMatrix(a.controller_R, b.controller_R, a.name + " controller_R");
  EXPECT_EQ(a.K.has_value(), b.K.has_value()) << a.name;
  if (a.K && b.K) ExpectSameMatrix(*a.K, *b.K, a.name + " K");
  ExpectSameMatrix(a.process_noise, b.process_noise, a.name + " process_noise");
  ExpectSameMatrix(a.initial_covariance, b.initial_covariance, a.name + " initial_covariance");
  ExpectSameMatrix(a.cost_Q, b.cost_Q, a.name + " cost_Q");
  EXPECT_EQ(a.fading_rate, b.fading_rate) << a.name;
}

void ExpectSameScenario(const ScenarioSpec& a, const ScenarioSpec& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.sample_period, b.sample_period);
  EXPECT_EQ(a.dynamics, b.dynamics);
  EXPECT_EQ(a.p_max, b.p_max);
  ASSERT_EQ(a.plants.size(), b.plants.size());
  for (std::size_t i = 0; i < a.plants.size(); ++i) ExpectSamePlant(a.plants[i], b.plants[i]);
  EXPECT_EQ(a.observation_state_variance, b.observation_state_variance);
  EXPECT_EQ(a.observation_fading_variance, b.observation_fading_variance);
  EXPECT_EQ(a.controller_uses_observation, b.controller_uses_observation);
  EXPECT_EQ(a.loss_action, b.loss_action);
  EXPECT_EQ(a.discount, b.discount);
  EXPECT_EQ(a.train_episodes, b.train_episodes);
  EXPECT_EQ(a.train_horizon, b.train_horizon);
  EXPECT_EQ(a.test_episodes, b.test_episodes);
  EXPECT_EQ(a.test_horizon, b.test_horizon);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.integrator.rtol, b.integrator.rtol);
  EXPECT_EQ(a.integrator.atol, b.integrator.atol);
  EXPECT_EQ(a.integrator.max_steps, b.integrator.max_steps);
  EXPECT_EQ(a.integrator.method, b.integrator.method);
}

void ExpectSameLearner(const LearnerSpec& a, const LearnerSpec& b) {
  const TrainOptions &x = a.train, &y = b.train;
  EXPECT_EQ(x.iterations, y.iterations);
  EXPECT_EQ(x.episodes, y.episodes);
  EXPECT_EQ(x.horizon, y.horizon);
  EXPECT_EQ(x.seed, y.seed);
  EXPECT_EQ(x.threads, y.threads);
  EXPECT_EQ(x.std_initial, y.std_initial);
  EXPECT_EQ(x.std_final, y.std_final);
  EXPECT_EQ(x.returns, y.returns);
  EXPECT_EQ(x.state_scale_baseline, y.state_scale_baseline);
  EXPECT_EQ(x.normalise_advantages, y.normalise_advantages);
  EXPECT_EQ(x.baseline, y.baseline);
  EXPECT_EQ(x.discount_weighting, y.discount_weighting);
  EXPECT_EQ(x.learning_rate, y.learning_rate);
  EXPECT_EQ(x.final_learning_rate, y.final_learning_rate);
  EXPECT_EQ(x.grad_clip, y.grad_clip);
  EXPECT_EQ(x.initial_scale_min, y.initial_scale_min);
  EXPECT_EQ(x.initial_scale_max, y.initial_scale_max);
  EXPECT_EQ(x.pretrain_iterations, y.pretrain_iterations);
  EXPECT_EQ(x.pretrain_learning_rate, y.pretrain_learning_rate);
  EXPECT_EQ(a.policy.architecture, b.policy.architecture);
  EXPECT_EQ(a.policy.features, b.policy.features);
  EXPECT_EQ(a.policy.hidden, b.policy.hidden);
  EXPECT_EQ(a.policy.embedding_dim, b.policy.embedding_dim);
  EXPECT_EQ(a.policy.unused_power_logit, b.policy.unused_power_logit);
  EXPECT_EQ(a.policy.precision, b.policy.precision);
  EXPECT_EQ(a.horizon_is_test, b.horizon_is_test);
}

class PaperScenarioFile : public ::testing::TestWithParam<PaperExperiment> {};

TEST_P(PaperScenarioFile, LoadsToExactlyThePaperScenario) {
  const formats::LoadedScenario loaded = formats::LoadScenario(ScenarioPath(GetParam()));
  ExpectSameScenario(loaded.spec, PaperScenario(GetParam()));
}

TEST_P(PaperScenarioFile, LearnerSectionOverTheTunedPresetGivesThePaperTunedLearner) {
  const formats::LoadedScenario loaded = formats::LoadScenario(ScenarioPath(GetParam()));
  ExpectSameLearner(formats::ParseLearner(loaded, TunedLearner()), PaperTunedLearner(GetParam()));
  EXPECT_EQ(formats::LearnerYaml(formats::ParseLearner(loaded, TunedLearner())),
            formats::LearnerYaml(PaperTunedLearner(GetParam())));
}

TEST_P(PaperScenarioFile, PaperPresetIgnoresTheLearnerSection) {
  const formats::LoadedScenario loaded = formats::LoadScenario(ScenarioPath(GetParam()));
  ExpectSameLearner(formats::ParseLearner(loaded, PaperLearner(true), /*apply=*/false), PaperLearner(true));
}

INSTANTIATE_TEST_SUITE_P(BothExperiments, PaperScenarioFile,
                         ::testing::Values(PaperExperiment::kClean, PaperExperiment::kNoisy),
                         [](const ::testing::TestParamInfo<PaperExperiment>& param) {
                           return param.param == PaperExperiment::kClean ? std::string("Clean") : std::string("Noisy");
                         });

TEST(PaperScenario, HasThePapersConstants) {
  // docs/model.md, "The paper scenarios".
  const ScenarioSpec clean = PaperScenario(PaperExperiment::kClean);
  EXPECT_EQ(clean.name, "paper-clean");
  EXPECT_EQ(clean.plants.size(), 15u);
  EXPECT_EQ(clean.p_max, 6.0);
  EXPECT_EQ(clean.observation_state_variance, 0.0);
  EXPECT_EQ(clean.train_episodes, 1000);
  EXPECT_EQ(clean.train_horizon, 5);
  EXPECT_EQ(clean.test_horizon, 30);
  const ScenarioSpec noisy = PaperScenario(PaperExperiment::kNoisy);
  EXPECT_EQ(noisy.name, "paper-noisy");
  EXPECT_EQ(noisy.plants.size(), 10u);
  EXPECT_EQ(noisy.p_max, 3.0);
  EXPECT_EQ(noisy.observation_state_variance, 0.4);
  EXPECT_EQ(noisy.observation_fading_variance, 0.4);
  EXPECT_EQ(noisy.train_episodes, 300);
  EXPECT_EQ(noisy.train_horizon, 10);
  EXPECT_EQ(noisy.test_episodes, 2000);
  EXPECT_EQ(noisy.test_horizon, 40);
  for (const ScenarioSpec* s : {&clean, &noisy}) {
    EXPECT_EQ(s->sample_period, 0.1);
    EXPECT_EQ(s->discount, 0.95);
    EXPECT_EQ(s->seed, 1u);
  }
}

TEST(PaperScenario, GeneralisesToMPlantsWithTheSameBudgetPerPlant) {
  for (int m : {1, 2, 7, 20, 100}) {
    const ScenarioSpec noisy = PaperScenario(PaperExperiment::kNoisy, m);
    const ScenarioSpec clean = PaperScenario(PaperExperiment::kClean, m);
    ASSERT_EQ(noisy.plants.size(), static_cast<std::size_t>(m));
    ASSERT_EQ(clean.plants.size(), static_cast<std::size_t>(m));
    EXPECT_NEAR(noisy.p_max, 0.3 * m, 1e-12 * m);
    EXPECT_NEAR(clean.p_max, 0.4 * m, 1e-12 * m);
    EXPECT_EQ(noisy.name, "paper-noisy-m" + std::to_string(m));
    for (int i = 0; i < m; ++i) {
      const auto& plant = dynamic_cast<const plants::ScalarPlant&>(*noisy.plants[i].plant);
      const double expected = m == 1 ? 0.5 : 0.5 + 1.5 * i / (m - 1);
      EXPECT_NEAR(plant.alpha(), expected, 1e-15) << "m " << m << " plant " << i;
      EXPECT_EQ(noisy.plants[i].name, "p" + std::to_string(i + 1));
    }
    const auto& last = dynamic_cast<const plants::ScalarPlant&>(*noisy.plants.back().plant);
    EXPECT_EQ(last.alpha(), m == 1 ? 0.5 : 2.0);  // numpy.linspace ends exactly at 2.0
  }
  EXPECT_EQ(PaperScenario(PaperExperiment::kNoisy, 10).name, "paper-noisy");
}

TEST(PaperScenario, RejectsZeroPlants) { EXPECT_THROW(PaperScenario(PaperExperiment::kNoisy, 0), InputError); }

TEST(LearnerPresets, PaperPresetPretrainsOnlyWhenAsked) {
  EXPECT_EQ(PaperLearner(true).train.pretrain_iterations, 2000);
  EXPECT_EQ(PaperLearner(false).train.pretrain_iterations, 0);
  EXPECT_FALSE(PaperLearner(true).horizon_is_test);
  EXPECT_TRUE(TunedLearner().horizon_is_test);
}

TEST(LearnerPresets, AllValidate) {
  for (const LearnerSpec& s : {TunedLearner(), PaperLearner(true), PaperLearner(false),
                               PaperTunedLearner(PaperExperiment::kClean), PaperTunedLearner(PaperExperiment::kNoisy)}) {
    EXPECT_NO_THROW(s.train.Validate());
    EXPECT_NO_THROW(s.policy.Validate());
  }
}

}  // namespace
}  // namespace wcs::rl

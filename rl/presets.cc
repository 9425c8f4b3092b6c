#include "wcs/rl/presets.h"

#include <memory>

#include "wcs/common/check.h"
#include "wcs/plants/plant.h"

namespace wcs::rl {

LearnerSpec TunedLearner() {
  LearnerSpec s;
  s.train.iterations = 2000;
  s.train.std_initial = 2.0;
  s.train.std_final = 0.1;
  s.train.returns = ReturnKind::kLogCost;
  s.train.state_scale_baseline = true;
  s.train.normalise_advantages = true;
  s.train.learning_rate = 1e-3;
  s.train.final_learning_rate = 3e-5;
  s.train.grad_clip = 1.0;
  s.train.initial_scale_min = 0.5;
  s.train.initial_scale_max = 20.0;
  s.train.pretrain_iterations = 2000;
  s.train.pretrain_learning_rate = 1e-3;
  s.policy.architecture = policy::Architecture::kCentral;
  s.policy.features = policy::InputFeatures::kScaleInvariant;
  s.horizon_is_test = true;
  return s;
}

LearnerSpec PaperLearner(bool pretrain) {
  LearnerSpec s;
  s.train.iterations = 2000;
  s.train.std_initial = 0.5;
  s.train.std_final = 0.5;
  s.train.returns = ReturnKind::kCost;
  s.train.state_scale_baseline = false;
  s.train.normalise_advantages = true;
  s.train.learning_rate = 3e-4;
  s.train.final_learning_rate = 3e-4;
  s.train.grad_clip = 0.0;
  s.train.initial_scale_min = 1.0;
  s.train.initial_scale_max = 1.0;
  s.train.pretrain_iterations = pretrain ? 2000 : 0;
  s.policy.architecture = policy::Architecture::kCentral;
  s.policy.features = policy::InputFeatures::kRaw;
  s.horizon_is_test = false;
  return s;
}

const char* ToString(PaperExperiment experiment) {
  return experiment == PaperExperiment::kClean ? "paper-clean" : "paper-noisy";
}

int PaperPlantCount(PaperExperiment experiment) { return experiment == PaperExperiment::kClean ? 15 : 10; }

PlantSpec PaperPlant(const std::string& name, double alpha) {
  PlantSpec p;
  p.name = name;
  p.plant = std::make_shared<plants::ScalarPlant>(alpha, 1.0);
  p.controller_Q = Matrix::Constant(1, 1, 1.0);
  p.controller_R = Matrix::Constant(1, 1, 0.1);
  p.process_noise = Matrix::Constant(1, 1, 1.0);
  p.initial_covariance = Matrix::Constant(1, 1, 1.0);
  p.cost_Q = Matrix::Constant(1, 1, 1.0);
  p.fading_rate = 1.0;
  return p;
}

ScenarioSpec PaperScenario(PaperExperiment experiment) {
  return PaperScenario(experiment, PaperPlantCount(experiment));
}

ScenarioSpec PaperScenario(PaperExperiment experiment, int m) {
  WCS_REQUIRE(m >= 1, "paper scenario: expected at least one plant, got " << m);
  const bool clean = experiment == PaperExperiment::kClean;
  ScenarioSpec s;
  s.name = ToString(experiment);
  if (m != PaperPlantCount(experiment)) s.name += "-m" + std::to_string(m);
  s.sample_period = 0.1;
  s.dynamics = Dynamics::kLinear;
  s.p_max = (clean ? 0.4 : 0.3) * m;  // 6 and 3 exactly at the paper's m
  // numpy.linspace(0.5, 2.0, m), as the scenario files' {linspace: [0.5, 2.0]} computes it.
  const double lo = 0.5, hi = 2.0;
  for (int i = 0; i < m; ++i) {
    const double alpha = m == 1 ? lo : i == m - 1 ? hi : lo + i * ((hi - lo) / (m - 1));
    s.plants.push_back(PaperPlant("p" + std::to_string(i + 1), alpha));
  }
  s.observation_state_variance = clean ? 0.0 : 0.4;
  s.observation_fading_variance = clean ? 0.0 : 0.4;
  s.controller_uses_observation = false;
  s.loss_action = LossAction::kOperatingPoint;
  s.discount = 0.95;
  s.train_episodes = clean ? 1000 : 300;
  s.train_horizon = clean ? 5 : 10;
  s.test_episodes = 2000;
  s.test_horizon = clean ? 30 : 40;
  s.seed = 1;
  return s;
}

LearnerSpec PaperTunedLearner(PaperExperiment experiment) {
  // Both experiments: the per-plant network on 300 episodes per iteration (for paper-noisy the
  // scenario's own train.episodes); paper-noisy's run in pairs on common random numbers, each
  // one's baseline the other's return. paper-clean: its logits water-filled on the (exact) observed
  // fading, logarithmic state features, a narrower exploration and scaled-cost returns
  // (docs/reproducing-the-paper.md).
  LearnerSpec s = TunedLearner();
  s.train.episodes = 300;
  s.policy.architecture = policy::Architecture::kPerPlant;
  s.policy.hidden = {32, 32};
  // paper-noisy: paired rollouts on common random numbers (learner.baseline = paired).
  if (experiment == PaperExperiment::kNoisy) s.train.baseline = Baseline::kPaired;
  if (experiment == PaperExperiment::kClean) {
    s.train.std_initial = 1.0;
    s.train.returns = ReturnKind::kScaledCost;
    s.policy.head = policy::PolicyHead::kWaterFill;
    s.policy.log_state = true;
  }
  return s;
}

}  // namespace wcs::rl

#pragma once
// The named configurations of the toolkit in one place: the learner presets (`--preset tuned`,
// `--preset paper`) and the paper's two experiments as typed scenarios. The scenario files
// scenarios/paper-clean.yaml and scenarios/paper-noisy.yaml hold the same constants
// (docs/model.md, "The paper scenarios"); tests/rl/presets_test.cc checks that they agree.

#include <string>

#include "wcs/policy/learned_policy.h"
#include "wcs/rl/reinforce.h"
#include "wcs/rl/scenario.h"

namespace wcs::rl {

/// Everything `wcs train` needs besides the scenario: REINFORCE's options and the policy network.
struct LearnerSpec {
  TrainOptions train;
  policy::LearnedPolicyConfig policy;
  bool horizon_is_test = true;  ///< train on the scenario's test horizon (the tuned default)
};

/// `--preset tuned` (the default; docs/reproducing-the-paper.md): 2000 iterations, exploration std
/// 2 -> 0.1, log-cost returns with the state-scale baseline, normalised advantages, learning rate
/// 1e-3 -> 3e-5, gradient clip 1, initial-state scale log-uniform in [0.5, 20], 2000 pre-training
/// iterations at 1e-3, the central 64-64 network on scale-invariant features, trained on the test
/// horizon. Episodes per iteration 0: the scenario's train.episodes.
LearnerSpec TunedLearner();

/// `--preset paper`: the paper's literal settings. 2000 iterations, exploration std 0.5, raw-cost
/// returns without the state-scale baseline, normalised advantages, learning rate 3e-4, no clip,
/// x_0 unscaled, the central 64-64 network on raw features, trained on train.horizon; 2000
/// pre-training iterations with `pretrain`, none without.
LearnerSpec PaperLearner(bool pretrain);

/// The paper's experiments (Lima, Eisen, Gatsis and Ribeiro, Sec. IV).
enum class PaperExperiment {
  kClean,  ///< experiment 1: 15 plants, p_max 6, exact observations
  kNoisy,  ///< experiment 2: 10 plants, p_max 3, observation noise 0.4
};

/// "paper-clean" or "paper-noisy", the scenario files' names.
const char* ToString(PaperExperiment experiment);

/// The paper's plant count: 15 (clean) or 10 (noisy).
int PaperPlantCount(PaperExperiment experiment);

/// One of the paper's scalar plants: dx/dt = alpha x + u (beta = 1), LQR weights Qc = 1,
/// Rc = 0.1, process noise W = 1, x_0 ~ N(0, S0 = 1), stage cost Q = 1, fading h ~ Exp(lambda = 1).
PlantSpec PaperPlant(const std::string& name, double alpha);

/// The experiment with the paper's m plants: exactly what LoadScenario gives for
/// scenarios/paper-clean.yaml or scenarios/paper-noisy.yaml (the `learner:` section aside, see
/// PaperTunedLearner).
ScenarioSpec PaperScenario(PaperExperiment experiment);

/// The experiment generalised to m >= 1 plants PaperPlant("p1" .. "pm", alpha_i) with
/// alpha = numpy.linspace(0.5, 2.0, m) (alpha_i = 0.5 + (i-1) (1.5 / (m-1)), the last exactly 2.0;
/// 0.5 for m = 1). The budget scales with m, the same per plant: p_max = 0.4 m (clean) or 0.3 m
/// (noisy), so 6 at m = 15 and 3 at m = 10. Everything else as in the paper: Ts = 0.1 s, linear
/// dynamics, observation variances 0 (clean) or 0.4 (noisy) with the controller on the true state,
/// a lost packet applies u* = 0, discount 0.95, train 1000 x 5 (clean) or 300 x 10 (noisy)
/// episodes x steps, test 2000 x 30 (clean) or 2000 x 40 (noisy), seed 1, default integrator.
/// The name is ToString(experiment), with "-m<m>" appended when m is not the paper's.
ScenarioSpec PaperScenario(PaperExperiment experiment, int m);

/// The learner `wcs train` uses on the experiment's scenario file with the tuned preset:
/// TunedLearner() with the file's `learner:` section applied: for both experiments 300 episodes
/// per iteration and the per-plant network with hidden layers [32, 32]; for paper-clean also the
/// water-fill head, the log-state features, exploration std 1.0 -> 0.1 and scaled-cost returns.
LearnerSpec PaperTunedLearner(PaperExperiment experiment);

}  // namespace wcs::rl

#pragma once
// Model-free REINFORCE (the paper's Algorithm 1) for the learned allocation policy, with the
// variance-reduction choices that make it work on the paper's experiments, each an option.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "wcs/policy/learned_policy.h"
#include "wcs/rl/adam.h"
#include "wcs/rl/critic.h"
#include "wcs/rl/environment.h"

namespace wcs::rl {

/// What the learner optimises per step.
enum class ReturnKind {
  kCost,     ///< the stage cost r_t (the paper)
  kLogCost,  ///< log r_t: every episode, small or large, counts alike
  /// The cost-to-go G_t = sum_{j>=t} gamma^{j-t} r_j divided by the state scale at t,
  /// ||x_obs,t||^2 + the batch median of ||x_obs,t||^2 at step t. Risk-neutral like kCost (the
  /// test objective is the mean cost), but the scale of the state the decision was taken in,
  /// which the action does not change, is divided out of its weight. REINFORCE only.
  kScaledCost,
};

const char* ToString(ReturnKind r);

/// The baseline subtracted from each step's return (REINFORCE).
enum class Baseline {
  kBatch,  ///< the per-step mean over the batch
  /// Episodes run in pairs on common random numbers: both members of a pair share the initial
  /// state, the initial scale, the fading, the observation noise, the packet draws and the
  /// process noise, and only their exploration noise differs; each member's baseline at step t
  /// is its partner's return at t. Unbiased: the partner's return does not depend on this
  /// member's exploration noise at t (docs/training.md, "Paired rollouts"). With an odd batch
  /// the last episode has no partner and its baseline is the mean of the others' returns.
  kPaired,
};

const char* ToString(Baseline b);

/// Every option of the learner. The presets `wcs train` starts from are rl::TunedLearner() and
/// rl::PaperLearner() (wcs/rl/presets.h); these defaults are neither. None of the options carries
/// plant, gain or channel knowledge.
struct TrainOptions {
  int iterations = 300;
  int episodes = 0;  ///< per iteration; 0: the scenario's train.episodes
  int horizon = 0;   ///< training horizon; 0: the scenario's train.horizon
  std::uint64_t seed = 1;
  int threads = 1;   ///< results do not depend on it

  // Exploration: one shared std of the Gaussian logits, scheduled geometrically over iterations.
  double std_initial = 0.5;
  double std_final = 0.1;

  // Returns and baselines.
  ReturnKind returns = ReturnKind::kLogCost;
  /// Subtract sum_{j>=t} gamma^{j-t} log ||x_obs,j||^2 (the state scale along the episode) from
  /// the return before the per-step batch mean (log returns only).
  bool state_scale_baseline = true;
  bool normalise_advantages = true;  ///< per step over the batch
  Baseline baseline = Baseline::kBatch;  ///< kPaired needs REINFORCE
  bool discount_weighting = false;   ///< weight step t by gamma^t (Algorithm 1 literally)

  // Optimiser: Adam with cosine decay from learning_rate to final_learning_rate.
  double learning_rate = 3e-4;
  double final_learning_rate = 3e-5;
  double grad_clip = 1.0;  ///< global gradient-norm clip; 0 disables

  // Training-state distribution: x_0 = x* + s (x_0' - x*), s log-uniform in [min, max].
  double initial_scale_min = 1.0;
  double initial_scale_max = 1.0;

  // Average-power constraint by primal-dual learning (docs/training.md, "Average-power
  // constraint"): with average_power > 0 the per-step learning signal c_t (r_t or log r_t)
  // becomes the Lagrangian c_t + lambda (sum_i p_i,t - average_power), and after each iteration
  // lambda <- max(0, lambda + dual_step (P - average_power)), P the mean of sum_i p_i,t over the
  // steps of the iteration's finite episodes (DualUpdate). 0: no constraint (lambda stays 0).
  double average_power = 0.0;
  double dual_step = 0.0;

  // Supervised pre-training on the control-aware heuristic.
  int pretrain_iterations = 0;
  double pretrain_learning_rate = 1e-3;

  /// The algorithm (REINFORCE, actor-critic, PPO) and the options of the critic and of PPO
  /// (wcs/rl/critic.h). With kReinforce nothing below is used and results are those of REINFORCE.
  ActorCriticOptions ac;

  /// Throws wcs::InputError naming the option.
  void Validate() const;
};

/// One row of train.csv.
struct IterationStats {
  int iteration = 0;
  double mean_cost = 0.0;   ///< mean discounted training cost (raw stage costs) over the batch
  double std_cost = 0.0;
  double grad_norm = 0.0;   ///< before clipping
  double exploration_std = 0.0;
  double learning_rate = 0.0;
  int diverged = 0;         ///< episodes of the batch that diverged (excluded from the update)
  int skipped = 0;          ///< 1 if no update was taken: non-finite or zero gradient (e.g. every episode diverged)
  double seconds = 0.0;     ///< wall time of the iteration (not written when reproducibility matters)
  /// With an average-power constraint: the batch's mean of sum_i p_i per step (finite episodes)
  /// and the dual variable lambda the iteration's Lagrangian used.
  double mean_power = 0.0;
  double dual = 0.0;
};

struct PretrainStats {
  int iterations = 0;
  double initial_loss = 0.0;  ///< cross-entropy to the heuristic's allocation, before
  double final_loss = 0.0;    ///< and after
};

/// Trains `policy` in place. Fits the input normalisation from rollouts of the control-aware
/// heuristic, pre-trains if asked, then runs `options.iterations` REINFORCE iterations. Calls
/// `progress` after every iteration (if given). Deterministic for a seed, for any thread count.
class Trainer {
 public:
  Trainer(const System& system, policy::LearnedPolicy& policy, TrainOptions options);

  /// Normalisation and pre-training; called by Run, public for tests.
  PretrainStats Prepare();
  /// One REINFORCE iteration (0-based index k). With `gradient_only`, the iteration's gradient
  /// estimate of the surrogate (before clipping) is written there and nothing is updated: the
  /// parameters, the optimiser and the dual variable stay as they are (for tests of the
  /// estimator).
  IterationStats Iterate(int k, Eigen::VectorXd* gradient_only = nullptr);
  /// Prepare, then every iteration.
  std::vector<IterationStats> Run(const std::function<void(const IterationStats&)>& progress = {});

  const TrainOptions& options() const { return o_; }
  /// The optimiser's state, for checkpoints.
  const Adam& adam() const { return adam_; }
  /// Continues from a checkpoint instead of calling Prepare(): the policy (parameters and
  /// normalisation) must already be restored; this restores the optimiser and the pre-training
  /// statistics. The next Iterate(k) then computes exactly what an uninterrupted run does, since
  /// every random draw of iteration k is a function of (seed, k) alone.
  void Restore(const Adam& adam, const PretrainStats& pretrain) {
    adam_ = adam;
    pretrain_ = pretrain;
  }
  /// The dual variable lambda of the next iteration (0 at the start; restored on resume).
  double dual() const { return dual_; }
  void set_dual(double lambda) { dual_ = lambda; }
  /// Projected dual ascent: max(0, lambda + step (measured - target)); lambda itself when the
  /// measurement is not finite (every episode diverged).
  static double DualUpdate(double lambda, double step, double measured, double target);
  const PretrainStats& pretrain_stats() const { return pretrain_; }
  /// The critic and its optimiser (actor-critic and PPO; null with REINFORCE), for checkpoints.
  const Critic* critic() const { return critic_.get(); }
  const Adam* critic_adam() const { return critic_adam_.get(); }
  /// Restores the critic from a checkpoint (with Restore): parameters, normalisation, optimiser.
  /// `fitted` false: the normalisation was not fitted yet (a checkpoint before iteration 0).
  void RestoreCritic(const Eigen::VectorXd& params, bool fitted, Vector offset, Vector scale, double target_offset,
                     double target_scale, const Adam& adam);
  int episodes() const { return N_; }
  int horizon() const { return T_; }

  /// The seed of the training streams (distinct from any evaluation seed).
  static std::uint64_t TrainingSeed(std::uint64_t seed);

 private:
  const System& sys_;
  policy::LearnedPolicy& policy_;
  TrainOptions o_;
  int N_ = 0, T_ = 0;
  std::uint64_t train_seed_ = 0;
  PretrainStats pretrain_;
  Adam adam_;
  // Workspaces kept across iterations (allocated on the first one): one environment and two
  // policy workspaces (rollout, gradient) per chunk, and the batch's stored history.
  std::vector<Environment> envs_;
  std::vector<policy::LearnedPolicyWorkspace> rollout_ws_, gradient_ws_;
  std::vector<Eigen::VectorXd> parts_;
  Matrix Z_, R_, L_, A_;
  Vector W_;  // per-sample gradient weights
  policy::IndexMatrix C_;  // scheduling head only: the ordered choice of every stored sample (N x cols)
  // The network's activations at every rollout step (layer l of the MLP: act_[l], network columns
  // of the stored batch in the same chunk-major order), so the gradient phase does not run the
  // forward pass again.
  // With a single-precision network: act_f_ holds every layer in float and act_ only the
  // output (double, for the Gaussian head).
  std::vector<Matrix> act_;
  std::vector<Eigen::MatrixXf> act_f_;

  // Actor-critic and PPO (rl/actor_critic.cc): the critic, its optimiser, the critic features of
  // every stored sample (F_, chunk-major columns), the observations (PPO: X_, H_) and their
  // per-work-item workspaces.
  std::unique_ptr<Critic> critic_;
  std::unique_ptr<Adam> critic_adam_;
  Matrix F_, X_, H_;
  std::vector<policy::MlpWorkspace> critic_ws_;
  std::vector<policy::LearnedPolicyWorkspace> ppo_ws_;
  /// Replaces the advantages A_ (on entry sum_{j>=t} gamma^{j-t} u_j, u the per-step return after
  /// the state-scale baseline) of the live episodes by GAE(gamma, lambda) on the critic, then fits
  /// the critic to the TD(lambda) returns A + V. `chunk`: episodes per rollout chunk.
  void CriticAdvantages(int it, const std::vector<unsigned char>& diverged, int chunk);
  /// PPO's epochs of clipped-surrogate minibatch steps on the stored batch (W_: norm * A per
  /// column); fills st.grad_norm (of the first step) and st.skipped.
  void PpoUpdate(int it, const std::vector<unsigned char>& diverged, int chunk, double sigma, IterationStats& st);
  // Deep-set policies also keep the observations of the stored batch in X_, H_ (act_ then holds
  // only the logits).
  // Average-power constraint: the dual variable and sum_i p_i of every stored step (N x T).
  double dual_ = 0.0;
  Matrix Pw_;
};

}  // namespace wcs::rl

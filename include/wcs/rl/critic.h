#pragma once
// The learned critic of the actor-critic and PPO learners: a state-value network V(s_t, t) over
// the same observations as the policy plus the steps to go (the horizon is finite), fitted to
// TD(lambda) returns, and generalised advantage estimation (Schulman et al., 2016).

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "wcs/policy/mlp.h"
#include "wcs/policy/policy.h"

namespace wcs::rl {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

/// Which learner `wcs train` runs.
enum class Algorithm {
  kReinforce,    ///< REINFORCE with the batch baseline (the paper's Algorithm 1)
  kActorCritic,  ///< one policy-gradient step on GAE advantages of a learned critic
  kPpo,          ///< PPO: several epochs of clipped-surrogate minibatch steps on GAE advantages
};

/// "reinforce", "actor-critic" or "ppo".
const char* ToString(Algorithm a);

/// Options of the critic and of PPO (unused by REINFORCE).
struct ActorCriticOptions {
  Algorithm algorithm = Algorithm::kReinforce;
  double gae_lambda = 0.95;                ///< GAE lambda in [0, 1]
  std::vector<int> critic_hidden = {64, 64};
  double critic_learning_rate = 1e-3;      ///< Adam, constant
  int critic_epochs = 4;                   ///< passes over the batch per iteration
  int critic_minibatches = 4;              ///< Adam steps per pass
  int ppo_epochs = 4;                      ///< passes over the batch per iteration (PPO)
  int ppo_minibatches = 4;                 ///< policy Adam steps per pass (PPO)
  double ppo_clip = 0.2;                   ///< clip epsilon of the probability ratio, > 0

  /// Throws wcs::InputError naming the option ("learner.gae_lambda ...").
  void Validate() const;
};

/// Generalised advantage estimates over a batch of finite-horizon episodes (rows: episodes,
/// columns: steps t = 0..T-1), with V(s_T) = 0 (the episode ends):
///   delta_t = u_t + gamma V_{t+1} - V_t,   A_t = sum_{l >= 0} (gamma lambda)^l delta_{t+l},
/// computed backwards as A_t = delta_t + gamma lambda A_{t+1}. lambda = 1: A_t = G_t - V_t (the
/// discounted return minus V); lambda = 0: A_t = delta_t (the TD error). u, V: N x T; A resized.
void Gae(const Eigen::Ref<const Matrix>& u, const Eigen::Ref<const Matrix>& V, double gamma, double lambda,
         Matrix* A);

/// V(s, t) = target_offset + target_scale * net((f(s, t) - offset) / scale), net an MLP with one
/// output. The features f of a sample, for a system of m plants (state dimension n):
///   [x_j / s (|x_j| / s for scalar plants); log s; h_obs; (T - t) / T],  s = ||x_obs||_2,
/// n + m + 2 entries: the policy's scale-invariant features and the fraction of steps to go. The
/// input normalisation (offset, scale) and the target normalisation are fitted once, on the first
/// batch, and kept (they are part of the checkpoint).
class Critic {
 public:
  Critic(const policy::SystemLayout& layout, int horizon, const std::vector<int>& hidden);

  int feature_dim() const { return net_.input_dim(); }
  Eigen::Index num_params() const { return net_.num_params(); }
  const Eigen::VectorXd& params() const { return net_.params(); }
  void set_params(const Eigen::Ref<const Eigen::VectorXd>& theta) { net_.set_params(theta); }
  /// He-uniform weights from `seed`, last layer scaled by 0.01 (V starts near target_offset).
  void Initialize(std::uint64_t seed);

  /// Raw features (feature_dim() x N) of N observations, all at step t.
  void Features(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs, int t,
                Eigen::Ref<Matrix> f) const;

  /// Fits the input normalisation (mean, std floored at 1e-6, over the columns with weight != 0)
  /// and the target normalisation (mean and std of y over the same columns). f: d x S, y, w: S.
  void Fit(const Eigen::Ref<const Matrix>& f, const Eigen::Ref<const Vector>& y, const Eigen::Ref<const Vector>& w);
  bool fitted() const { return fitted_; }
  const Vector& offset() const { return offset_; }
  const Vector& scale() const { return scale_; }
  double target_offset() const { return target_offset_; }
  double target_scale() const { return target_scale_; }
  /// Restores a fitted normalisation (a checkpoint).
  void set_normalisation(Vector offset, Vector scale, double target_offset, double target_scale);

  /// V for raw features f (d x N); v has N entries. ws: one per thread.
  void Values(const Eigen::Ref<const Matrix>& f, policy::MlpWorkspace* ws, Eigen::Ref<Vector> v) const;

  /// The weighted squared error in normalised target units,
  ///   L = sum_n w_n (net(f_n) - (y_n - target_offset) / target_scale)^2 / 2,
  /// and (if grad) adds dL/dtheta to grad (num_params()).
  double Loss(const Eigen::Ref<const Matrix>& f, const Eigen::Ref<const Vector>& y, const Eigen::Ref<const Vector>& w,
              policy::MlpWorkspace* ws, Eigen::VectorXd* grad) const;

 private:
  policy::SystemLayout layout_;
  int horizon_ = 1;
  policy::Mlp net_;
  Vector offset_, scale_;
  double target_offset_ = 0.0, target_scale_ = 1.0;
  bool fitted_ = false;
};

}  // namespace wcs::rl

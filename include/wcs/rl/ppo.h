#pragma once
// PPO's clipped surrogate (Schulman et al., 2017) for the Gaussian-softmax learned policy, in the
// cost-minimising form the learner uses.

#include <Eigen/Dense>

#include "wcs/policy/learned_policy.h"

namespace wcs::rl {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

/// The clipped surrogate of a block of S stored samples, to be minimised (costs, not rewards):
///   L(theta) = sum_j max(r_j w_j, clip(r_j, 1 - eps, 1 + eps) w_j),
///   r_j = pi_theta(a_j | s_j) / pi_old(a_j | s_j) = exp(log pi(a_j | mu_j(theta)) - log pi(a_j | mu_old,j)),
/// w_j the weighted cost advantage of sample j (A_j / S for a minibatch mean). With the Gaussian
/// head at one fixed std sigma, log pi(a | mu) = -||a - mu||^2 / (2 sigma^2) + const. The
/// gradient (added to grad when given) is
///   dL/dtheta = sum_j [unclipped_j] w_j r_j d log pi(a_j | mu_j) / dtheta,
/// where unclipped_j is false when the clipped term is the larger one (w_j > 0 and r_j < 1 - eps,
/// or w_j < 0 and r_j > 1 + eps): there L is flat in theta. At theta = theta_old (r = 1) this is
/// the policy-gradient (REINFORCE) gradient sum_j w_j d log pi_j / dtheta.
/// x_obs: n x S, h_obs: m x S, a and mu_old: k x S, w: S. Returns L; *clipped counts the samples
/// whose gradient was cut (if given). ws: one per thread.
double PpoSurrogate(const policy::LearnedPolicy& policy, const Eigen::Ref<const Matrix>& x_obs,
                    const Eigen::Ref<const Matrix>& h_obs, const Eigen::Ref<const Matrix>& a,
                    const Eigen::Ref<const Matrix>& mu_old, double sigma, const Eigen::Ref<const Vector>& w,
                    double clip, policy::LearnedPolicyWorkspace* ws, Eigen::Ref<Vector>* grad, int* clipped = nullptr);

}  // namespace wcs::rl

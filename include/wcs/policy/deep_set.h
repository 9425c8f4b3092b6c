#pragma once
// A permutation-equivariant (deep-set) network from per-plant features to the logits of a
// Gaussian-softmax head, with parameters that do not depend on the number of plants m: a policy
// trained at one m runs at another without retraining.

#include <cstdint>
#include <vector>

#include "wcs/policy/mlp.h"
#include "wcs/policy/policy.h"

namespace wcs::policy {

/// Buffers of one DeepSetNetwork evaluation (per thread; sized on first use, reused after).
struct DeepSetWorkspace {
  MlpWorkspace phi, rho, omega;
  Matrix pooled;    ///< P x N, g_e = mean_i phi(f_{e,i})
  Matrix rho_in;    ///< (F + P [+ P]) x (N m), column e m + i = [f_{e,i}; g_e [; n_{e,i}]]
  Matrix d_rho_in;  ///< dL/d rho_in
  Matrix d_pooled;  ///< P x N
  Matrix d_phi;     ///< P x (N m)
  Matrix d_omega_in;
};

/// One round of mean pooling (Zaheer et al., Deep Sets), for plant i of sample e with normalised
/// features f_{e,i} in R^F (column e m + i of the input, F x (N m)):
///   phi_{e,i} = phi(f_{e,i}) in R^P               (MLP F -> hidden -> P, P = hidden.back())
///   g_e       = (1/m) sum_i phi_{e,i}              (mean, not sum: O(1) for any m)
///   mu_{e,i}  = rho([f_{e,i}; g_e])                (MLP F + P -> hidden -> 1), i = 1..m
///   mu_{e,m+1} = omega(g_e) + log m                (unused-power logit, optional; affine P -> 1)
/// With a graph (graph_pool; the interference gains of the scenario, LearnedPolicy), rho also
/// sees the neighbourhood pool of plant i over the graph's weights W (m x m, given to Forward):
///   n_{e,i}   = sum_j W_ij phi_{e,j}               mu_{e,i} = rho([f_{e,i}; g_e; n_{e,i}])
/// which is one round of graph convolution (message passing); permuting the plants together
/// with W's rows and columns still permutes mu_1..m.
/// The log m offset keeps the unused share exp(omega) / (mean_i exp(mu_i) + exp(omega)) of the
/// softmax independent of m. Permuting the plants permutes mu_1..m and leaves mu_{m+1} unchanged.
/// Parameters theta = [theta_phi; theta_rho; theta_omega] (each in Mlp's layout); their number
/// depends on F and hidden only.
class DeepSetNetwork {
 public:
  DeepSetNetwork(int feature_dim, const std::vector<int>& hidden, bool unused_power_logit, bool graph_pool = false);

  /// Layer sizes of the three networks (omega's is empty without the unused-power logit).
  static std::vector<int> PhiSizes(int feature_dim, const std::vector<int>& hidden);
  static std::vector<int> RhoSizes(int feature_dim, const std::vector<int>& hidden, bool graph_pool = false);
  /// Number of parameters, without allocating a network.
  static long long NumParams(int feature_dim, const std::vector<int>& hidden, bool unused_power_logit,
                             bool graph_pool = false);

  int feature_dim() const { return phi_.input_dim(); }
  int pooled_dim() const { return phi_.output_dim(); }
  bool unused_power_logit() const { return unused_; }
  bool graph_pool() const { return graph_; }
  const Mlp& phi() const { return phi_; }
  const Mlp& rho() const { return rho_; }
  const Mlp& omega() const { return omega_; }

  Eigen::Index num_params() const { return phi_.num_params() + rho_.num_params() + (unused_ ? omega_.num_params() : 0); }
  void set_params(const Eigen::Ref<const Vector>& theta);
  /// All parameters in the layout above.
  Vector params() const;
  void set_precision(MlpPrecision precision);

  /// He-uniform weights from `seed` (phi, rho and omega from distinct derived seeds); rho's and
  /// omega's last layers scaled by 0.01 so that the initial allocation is nearly equal.
  void Initialize(std::uint64_t seed);

  /// Logits (m or m + 1 rows) x N from the normalised features `in` (F x (N m)), into *logits.
  /// With graph_pool(), `graph` is W (m x m); otherwise it must be null.
  void Forward(const Eigen::Ref<const Matrix>& in, int m, DeepSetWorkspace* ws, Matrix* logits,
               const Matrix* graph = nullptr) const;
  /// Adds dL/dtheta to grad (num_params()) for dL/dmu = dmu at the last Forward on ws (with the
  /// same graph).
  void Backward(const Eigen::Ref<const Matrix>& dmu, int m, DeepSetWorkspace* ws, Eigen::Ref<Vector> grad,
                const Matrix* graph = nullptr) const;

 private:
  Mlp phi_, rho_, omega_;
  bool unused_ = false;
  bool graph_ = false;
};

}  // namespace wcs::policy

#pragma once
// Adam (Kingma and Ba, 2015) on one parameter vector.

#include <Eigen/Dense>

namespace wcs::rl {

struct AdamOptions {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
};

/// theta <- theta - lr * m_hat / (sqrt(v_hat) + eps), with the bias-corrected moment estimates
/// m_hat = m / (1 - beta1^t), v_hat = v / (1 - beta2^t) of the gradient.
class Adam {
 public:
  Adam(Eigen::Index size, AdamOptions options = {});
  void Step(Eigen::Ref<Eigen::VectorXd> theta, const Eigen::Ref<const Eigen::VectorXd>& grad, double lr);
  long steps() const { return t_; }
  const Eigen::VectorXd& first_moment() const { return m_; }
  const Eigen::VectorXd& second_moment() const { return v_; }
  /// Restores a saved state (a checkpoint): the moments (size() entries each) and the step count.
  void Restore(const Eigen::VectorXd& m, const Eigen::VectorXd& v, long steps);

 private:
  AdamOptions o_;
  Eigen::VectorXd m_, v_;
  long t_ = 0;
};

}  // namespace wcs::rl

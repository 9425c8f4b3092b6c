#include "wcs/rl/adam.h"

#include <cmath>

#include "wcs/common/check.h"

namespace wcs::rl {

Adam::Adam(Eigen::Index size, AdamOptions options)
    : o_(options), m_(Eigen::VectorXd::Zero(size)), v_(Eigen::VectorXd::Zero(size)) {}

void Adam::Step(Eigen::Ref<Eigen::VectorXd> theta, const Eigen::Ref<const Eigen::VectorXd>& grad, double lr) {
  WCS_CHECK(theta.size() == m_.size() && grad.size() == m_.size(), "Adam: size mismatch");
  ++t_;
  m_ = o_.beta1 * m_ + (1.0 - o_.beta1) * grad;
  v_ = o_.beta2 * v_ + (1.0 - o_.beta2) * grad.cwiseAbs2();
  const double c1 = 1.0 - std::pow(o_.beta1, static_cast<double>(t_));
  const double c2 = 1.0 - std::pow(o_.beta2, static_cast<double>(t_));
  theta.array() -= lr * (m_.array() / c1) / ((v_.array() / c2).sqrt() + o_.epsilon);
}

void Adam::Restore(const Eigen::VectorXd& m, const Eigen::VectorXd& v, long steps) {
  WCS_CHECK(m.size() == m_.size() && v.size() == v_.size() && steps >= 0, "Adam: restored state does not fit");
  m_ = m;
  v_ = v;
  t_ = steps;
}

}  // namespace wcs::rl

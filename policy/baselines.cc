#include "wcs/policy/baselines.h"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "wcs/common/check.h"

namespace wcs::policy {

EqualPolicy::EqualPolicy(const SystemLayout& layout) : share_(layout.p_max / layout.m()) {
  WCS_CHECK(layout.m() > 0, "a policy needs at least one plant");
}

void EqualPolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  const Eigen::Ref<const Matrix>& h_obs = obs.h;
  WCS_CHECK(p.rows() == h_obs.rows() && p.cols() == h_obs.cols(), "allocation has the wrong shape");
  p.setConstant(share_);
}

ControlAwarePolicy::ControlAwarePolicy(const SystemLayout& layout) : layout_(layout) {
  WCS_CHECK(layout.m() > 0, "a policy needs at least one plant");
  for (const PlantSlot& s : layout_.plants) {
    // Symmetric square root of the positive semidefinite Q, so d = ||Q^{1/2} (x - x*)||.
    Eigen::SelfAdjointEigenSolver<Matrix> es(s.Q);
    q_sqrt_.push_back(es.operatorSqrt());
  }
}

void ControlAwarePolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  const Eigen::Ref<const Matrix>& x_obs = obs.x;
  const Eigen::Ref<const Matrix>& h_obs = obs.h;
  const int m = layout_.m();
  const Eigen::Index N = x_obs.cols();
  WCS_CHECK(x_obs.rows() == layout_.state_dim, "expected " << layout_.state_dim << " state rows, got " << x_obs.rows());
  WCS_CHECK(p.rows() == m && p.cols() == N && h_obs.cols() == N, "allocation has the wrong shape");
  for (int i = 0; i < m; ++i) {
    const PlantSlot& s = layout_.plants[i];
    if (s.dim == 1) {
      const double w = q_sqrt_[i](0, 0);
      p.row(i) = ((x_obs.row(s.offset).array() - s.x_op[0]).abs() * w).matrix();
    } else {
      p.row(i) = (q_sqrt_[i] * (x_obs.middleRows(s.offset, s.dim).colwise() - s.x_op))
                     .colwise()
                     .norm();
    }
  }
  for (Eigen::Index e = 0; e < N; ++e) {
    const double total = p.col(e).sum();
    if (total > 0.0 && std::isfinite(total)) {
      p.col(e) *= layout_.p_max / total;
    } else {
      p.col(e).setConstant(layout_.p_max / m);
    }
  }
}

}  // namespace wcs::policy

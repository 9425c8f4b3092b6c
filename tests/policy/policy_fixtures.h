#pragma once
// Fixtures shared by the policy network tests: a layout of m identical plants, reproducible test
// matrices, and the central-difference check of a network's gradient.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "wcs/common/random.h"
#include "wcs/policy/learned_policy.h"

namespace wcs::policy {

/// m plants of state dimension `dim` (x* = 0, Q = I), stacked in order, budget p_max.
inline SystemLayout PlantLayout(int m, int dim, double p_max = 3.0) {
  SystemLayout l;
  for (int i = 0; i < m; ++i) {
    PlantSlot s;
    s.name = "p" + std::to_string(i);
    s.offset = i * dim;
    s.dim = dim;
    s.x_op = Vector::Zero(dim);
    s.Q = Matrix::Identity(dim, dim);
    l.plants.push_back(s);
  }
  l.state_dim = m * dim;
  l.p_max = p_max;
  return l;
}

/// rows x cols standard normals times `scale`, from the test stream (seed, rows, cols).
inline Matrix TestNormals(int rows, int cols, std::uint64_t seed, double scale) {
  random::RandomStream rs(seed, random::Purpose::kTest, rows, cols);
  Matrix M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = scale * rs.Normal();
  return M;
}

/// For L(theta) = sum(W .* mu(theta)), the largest relative error max_j |fd_j - grad_j| / max(1,
/// |fd_j|) of `grad` (dL/dtheta at theta) against central differences with step h. Leaves the
/// policy's parameters at theta.
inline double WorstLogitsGradientError(LearnedPolicy& pol, const Vector& theta, const Matrix& X, const Matrix& H,
                                       const Matrix& W, const Vector& grad, double h = 1e-6) {
  LearnedPolicyWorkspace ws;
  double worst = 0.0;
  for (Eigen::Index j = 0; j < pol.num_params(); ++j) {
    Vector tp = theta, tm = theta;
    tp[j] += h;
    tm[j] -= h;
    pol.set_params(tp);
    const double lp = (W.array() * pol.Logits(X, H, &ws).array()).sum();
    pol.set_params(tm);
    const double lm = (W.array() * pol.Logits(X, H, &ws).array()).sum();
    const double fd = (lp - lm) / (2 * h);
    worst = std::max(worst, std::abs(fd - grad[j]) / std::max(1.0, std::abs(fd)));
  }
  pol.set_params(theta);
  return worst;
}

}  // namespace wcs::policy

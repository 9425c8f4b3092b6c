#pragma once
// Baseline allocations from the paper.

#include "wcs/policy/policy.h"

namespace wcs::policy {

/// p_i = p_max / m for every plant, whatever is observed.
class EqualPolicy : public AllocationPolicy {
 public:
  explicit EqualPolicy(const SystemLayout& layout);
  std::string name() const override { return "equal"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;

 private:
  double share_;
};

/// The control-aware heuristic: power proportional to each plant's observed distance from
/// equilibrium, d_i = sqrt((x_obs_i - x*_i)' Q_i (x_obs_i - x*_i)) (|x_obs_i - x*_i| for scalar
/// plants with Q = 1), p_i = p_max d_i / sum_j d_j, which sums to p_max. When the sum is zero or
/// not finite (an observation of inf or NaN) the power is split equally.
class ControlAwarePolicy : public AllocationPolicy {
 public:
  explicit ControlAwarePolicy(const SystemLayout& layout);
  std::string name() const override { return "control-aware"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;

 private:
  SystemLayout layout_;
  std::vector<Matrix> q_sqrt_;  // symmetric square root Q^{1/2} of each plant's cost weight Q
};

}  // namespace wcs::policy

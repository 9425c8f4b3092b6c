#pragma once
// Scheduling baselines for N = channel.channels orthogonal channels shared by m > N plants: at each
// instant each picks at most N plants to transmit and splits p_max among them (docs/scheduling.md).
// With N = m (or no channel.channels) they give the same powers as equal, control-aware and
// myopic-optimal.

#include <vector>

#include "wcs/policy/myopic_optimal.h"
#include "wcs/policy/policy.h"

namespace wcs::policy {

/// The N plants of the largest scores, tie broken by the lower plant index, written to chosen[0..N)
/// in increasing plant index. A NaN score counts as -inf. `order` is scratch of m entries.
void TopN(const double* score, int m, int N, int* order, int* chosen);

/// Round-robin: at step t the plants (t N + k) mod m, k = 0..N-1, each with p_max / N; the others 0.
/// Every plant gets its turn once in ceil(m / N) steps (exactly once per m / N steps when N divides
/// m). Ignores the observations. N = m: p_max / m to everyone (the equal split).
class RoundRobinPolicy : public AllocationPolicy {
 public:
  explicit RoundRobinPolicy(const SystemLayout& layout);
  std::string name() const override { return "round-robin"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;

 private:
  int m_, n_;
  double p_max_;
};

/// Largest-|x| first (control-aware scheduling): the N plants of the largest observed
/// d_i = ||Q_i^{1/2} (x_obs,i - x*_i)|| (TopN), power among them as control-aware gives it,
/// p_i = p_max d_i / sum_{j chosen} d_j; if that sum is 0 or not finite, p_max / N to each chosen
/// plant. N = m: control-aware.
class LargestFirstPolicy : public AllocationPolicy {
 public:
  explicit LargestFirstPolicy(const SystemLayout& layout);
  std::string name() const override { return "largest-x-first"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;

 private:
  SystemLayout layout_;
  int n_;
  std::vector<Matrix> q_sqrt_;
};

/// Max-weight on the myopic gain: weights w_i = max(0, h_obs,i) D_i (D_i the one-step expected
/// cost reduction of MyopicGain), the N plants of the largest w (TopN), and among them the
/// myopic-optimal water-filling (MyopicOptimalPolicy::WaterFill on the chosen plants, in plant
/// order): the powers that maximise sum_{chosen} q(h_i, p_i) D_i with sum p = p_max. N = m:
/// myopic-optimal, to the bit.
class MaxWeightPolicy : public AllocationPolicy {
 public:
  explicit MaxWeightPolicy(MyopicGain gain);
  std::string name() const override { return "max-weight"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;

 private:
  MyopicGain gain_;
  int n_;
};

}  // namespace wcs::policy

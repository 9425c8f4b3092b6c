#pragma once
// The exact (dynamic-programming) allocation for one or two scalar linear plants with exact
// observations (docs/optimality.md): the table of smoothed costs-to-go that rl::SolveDp computes,
// the greedy one-step look-ahead both the solver and the policy use, and the policy itself.

#include <memory>
#include <string>
#include <vector>

#include "wcs/policy/policy.h"

namespace wcs::policy {

/// One scalar plant as the dynamic program sees it, in its deviation d = x - x*:
///   d_{t+1} = a_closed d_t + w_t   if the packet arrives,   a_open d_t + w_t   if it is lost,
/// w_t ~ N(0, noise_var), stage cost cost_q d^2, h ~ Exp(fading_rate), d_0 ~ N(0, initial_var).
struct DpPlant {
  double a_open = 1.0;       ///< A
  double a_closed = 0.0;     ///< A - B K
  double cost_q = 1.0;       ///< Q
  double noise_var = 0.0;    ///< W
  double initial_var = 0.0;  ///< S0
  double fading_rate = 1.0;  ///< lambda
  double x_op = 0.0;         ///< x*
  double scale = 1.0;        ///< s: grid coordinate xi = asinh(|d| / s)
};

/// The state grid of one plant: nodes d_k = s sinh(k xi_max / (nodes - 1)), k = 0..nodes-1, on
/// |d| (the costs-to-go are even in every d_i).
struct DpAxis {
  int nodes = 0;
  double xi_max = 0.0;
  double scale = 1.0;
  double step() const { return xi_max / (nodes - 1); }
  double node(int k) const;
  double box() const;  ///< the largest node, s sinh(xi_max)
};

/// The grid of m = 1 or 2 plants (node index k_1 * nodes_2 + k_2) and its interpolant: a value V
/// is stored as G = V / omega, omega(d) = 1 + sum_i (d_i / s_i)^2, interpolated by tensor
/// Catmull-Rom cubics in xi (reflected at xi = 0, linear ghost node past the last one); a point
/// outside the box is moved along its ray to the box (d -> c d, c = min_i box_i / |d_i|) and
/// gets G there times its own omega: quadratic growth along rays.
struct DpGrid {
  std::vector<DpAxis> axes;
  int size() const;
  /// Deviation of node `index` (m entries).
  void Node(int index, double* d) const;
  static double Omega(const std::vector<DpAxis>& axes, const double* d);
  /// V(d) from the stored G values (size() entries).
  double Interpolate(const double* g, const double* d) const;
};

/// What `wcs dp --out` writes and the `dp` policy reads (formats/dp_table.h). next_value[t]
/// (t = 0..T-1) holds G of Vbar_{t+1}(d) = E_w V_{t+1}(d + w) at the grid nodes, Vbar_T = 0.
struct DpTable {
  std::string scenario, scenario_hash;
  int horizon = 0;
  double p_max = 0.0;
  int action_points = 17;
  std::vector<DpPlant> plants;
  DpGrid grid;
  std::vector<std::vector<double>> next_value;
  double value = 0.0;        ///< J at t = 0 from this table's computation
  double error_bound = -1.0; ///< the stated bound on |J - J_exact|, < 0 when not measured
  int m() const { return static_cast<int>(plants.size()); }
};

/// The expected cost-to-go of each packet outcome after the allocation at deviation d with the
/// smoothed next value g (nullptr: zero): C[s_1 + 2 s_2] = sum_i Q_i mu_i^2 + Vbar(mu),
/// mu_i = (s_i ? a_closed : a_open) d_i (4 entries for m = 2, 2 for m = 1).
void DpOutcomeCosts(const DpTable& table, const double* g, const double* d, double* C);

/// The power split between two plants: minimises over p_1 in [0, p_max], p_2 = p_max - p_1,
///   F(p_1) = C00 + q_1 (C10 - C00) + q_2 (C01 - C00) + q_1 q_2 (C11 - C10 - C01 + C00),
/// q_i = 1 - exp(-h_i p_i), on the action grid p_1 = p_max k / (K - 1), k = 0..K-1 (q1[k], q2[k]
/// the grid's success probabilities), then one parabolic step through the best grid point and its
/// neighbours, kept if it is lower. Returns min F - C00; *p1 the minimiser.
double DpBestSplit(const double* C, double h1, double h2, double p_max, int K, const double* q1, const double* q2,
                   double* p1);

/// The success probabilities of the action grid: q1[k] = 1 - exp(-h1 p_k),
/// q2[k] = 1 - exp(-h2 (p_max - p_k)), p_k = p_max k / (K - 1).
void DpActionGrid(double h1, double h2, double p_max, int K, double* q1, double* q2);

/// The DP allocation: at step t, with the observed (= true) state and fading, the split that
/// minimises the expected cost-to-go of the table's next_value[t]; one plant gets p_max. The
/// whole budget is always spent (success is increasing in power). Throws wcs::InputError naming
/// `source` when a step is past the table's horizon. A run shorter than the table's horizon is not
/// seen here (the Observation does not carry T): the commands check it before the run
/// (formats::CheckDpHorizons).
class DpPolicy : public AllocationPolicy {
 public:
  DpPolicy(const SystemLayout& layout, std::shared_ptr<const DpTable> table, std::string source);
  std::string name() const override { return "dp"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;
  const DpTable& table() const { return *table_; }

 private:
  SystemLayout layout_;
  std::shared_ptr<const DpTable> table_;
  std::string source_;
};

/// A constant allocation p (m powers, p >= 0, sum <= p_max), whatever is observed: registered as
/// fixed:P1/P2/... Its expected cost has a closed form for scalar linear plants
/// (rl::ConstantAllocationCost), which makes it the control variate of a Monte Carlo check of the
/// dp policy (docs/optimality.md).
class FixedPolicy : public AllocationPolicy {
 public:
  explicit FixedPolicy(Vector powers) : powers_(std::move(powers)) {}
  std::string name() const override { return "fixed"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& /*obs*/, Eigen::Ref<Matrix> p) const override { p.colwise() = powers_; }

 private:
  Vector powers_;
};

}  // namespace wcs::policy

#pragma once
// The exact reference: the finite-horizon dynamic-programming optimum of the test cost
// J = E sum_{t=1}^T r_t for one or two scalar linear plants with exact observations of state and
// fading (docs/optimality.md has the method and its error bound).
//
// With d the deviation x - x*, V_T = 0 and, for t = T-1..0,
//   V_t(d) = sum_i Q_i W_i + E_h min_{p_1 + p_2 = p_max} sum_s P(s | h, p) C_s(d),
//   C_s(d) = sum_i Q_i mu_i(s)^2 + Vbar_{t+1}(mu(s)),   mu_i(s) = (s_i ? A_i - B_i K_i : A_i) d_i,
//   Vbar_{t+1}(mu) = E_w V_{t+1}(mu + w),   P(s | h, p) = prod_i q_i^{s_i} (1 - q_i)^{1 - s_i},
//   q_i = 1 - exp(-h_i p_i),
// and J = E_{d_0 ~ N(0, S0)} V_0(d_0). Vbar and V live on the grid of policy::DpGrid; w and d_0
// are integrated by Gauss-Hermite, h by a graded Gauss-Legendre rule (FadingRule), the split by
// policy::DpBestSplit.

#include <string>
#include <vector>

#include "wcs/policy/dp_policy.h"
#include "wcs/rl/environment.h"

namespace wcs::rl {

/// The numerical method's sizes.
struct DpOptions {
  int nodes = 48;           ///< state grid nodes per plant (>= 4)
  double box = 1000.0;      ///< grid half-width per plant in units of its scale s_i = sqrt(max(W_i, S0_i))
  int fading_points = 12;   ///< fading bins per plant (FadingRule: 3 nodes each)
  int noise_points = 12;    ///< Gauss-Hermite nodes per plant for w and d_0
  int action_points = 17;   ///< grid of p_1 in [0, p_max] (then one parabolic step)
  int threads = 1;          ///< the result does not depend on it
};

/// The DP model of a system: one policy::DpPlant per plant. Throws wcs::InputError
/// "WHERE: KEY: expected ..., got ..." for what the dynamic program does not support: more than
/// two plants, a plant of state dimension > 1, nonlinear dynamics, observation noise, the hold
/// loss action.
std::vector<policy::DpPlant> DpPlants(const System& system, const std::string& where);

struct DpSolution {
  double value = 0.0;          ///< J at t = 0 (E over x_0)
  policy::DpTable table;       ///< next_value for t = 0..T-1; value filled in
  /// Grid nodes and steps at which closing a loop would raise the expected cost-to-go
  /// (C_{s with s_i = 1} > C_{s with s_i = 0} beyond rounding): 0 means spending the whole budget
  /// is optimal at every node (success is increasing in power).
  long long monotonicity_violations = 0;
  double seconds = 0.0;        ///< wall time
};

/// Solves the dynamic program for `horizon` steps.
DpSolution SolveDp(const System& system, int horizon, const DpOptions& options, const std::string& where = "scenario");

/// One refinement of the error study: the options changed in one respect and the value it gives.
struct DpRefinement {
  std::string what;
  DpOptions options;
  double value = 0.0;
  double delta = 0.0;  ///< value - base value
  double seconds = 0.0;
};

struct DpErrorStudy {
  DpSolution base;
  std::vector<DpRefinement> refinements;
  /// 2 sum_k |delta_k|: each delta is, to first order, the error of the base run in that respect
  /// (the refined run halves the step), and a method of order >= 1 leaves at most as much again
  /// in the refined run. Stored in base.table.error_bound.
  double bound = 0.0;
};

/// SolveDp with `options`, then with the state grid step halved (2 nodes - 1), the box ten times
/// wider at the same step, the fading bins doubled, the Gauss-Hermite nodes doubled and the action
/// grid step halved, each alone.
DpErrorStudy SolveDpWithErrorBound(const System& system, int horizon, const DpOptions& options,
                                   const std::string& where = "scenario");

/// The expected test cost of the constant allocation p (m powers) in closed form, for scalar
/// linear plants (DpPlants): packets of plant i arrive independently with probability
/// qbar_i = E[1 - exp(-h p_i)] = p_i / (lambda_i + p_i), so
/// sigma2_{t+1} = (qbar (A - BK)^2 + (1 - qbar) A^2) sigma2_t + W, sigma2_0 = S0, and
/// J = sum_i Q_i sum_{t=1}^T sigma2_{i,t}.
double ConstantAllocationCost(const std::vector<policy::DpPlant>& plants, const std::vector<double>& p, int horizon);

/// The fading correlation rho of plant 0 when the system's fading is Gauss-Markov (DpPlants
/// accepts it for one plant only), else 0 with `*gauss_markov` false.
double DpFadingCorrelation(const System& system, bool* gauss_markov);

/// The sizes of GaussMarkovCost's method.
struct GaussMarkovOptions {
  int nodes = 961;       ///< nodes of the grid of u = lambda h on [0, u_max] (4-point interpolation)
  double u_max = 40.0;   ///< end of the grid; P(u > 40) = e^-40 under the marginal Exp(1)
  int quadrature = 32;   ///< Gauss-Hermite nodes per real component of the innovation
};

/// The expected test cost J = E sum_{t=1}^T Q d_t^2 of one scalar plant sent the constant power
/// p at every step, over Gauss-Markov fading with correlation rho in [0, 1) and marginal
/// Exp(lambda), h_0 ~ Exp(lambda), d_0 ~ N(0, S0). The cost-to-go is quadratic in the state,
/// V_t(d, u) = alpha_t(u) d^2 + beta_t(u) with u = lambda h, and given u the next u' is
/// independent of the packet and the noise, so, with m(u) = q(u) (A - BK)^2 + (1 - q(u)) A^2,
/// q(u) = 1 - exp(-u p / lambda), and abar(u) = E[alpha_{t+1}(u') | u]:
///   alpha_t(u) = (Q + abar(u)) m(u),   beta_t(u) = (Q + abar(u)) W + E[beta_{t+1}(u') | u],
/// alpha_T = beta_T = 0, J = S0 E[alpha_0(u_0)] + E[beta_0(u_0)]. u' = |rho g + s e|^2 with
/// |g|^2 = u, s = sqrt(1 - rho^2), e ~ CN(0, 1): the expectation is a tensor Gauss-Hermite rule
/// over e's two components, alpha and beta between the grid nodes 4-point Lagrange
/// interpolation (constant beyond u_max). rho = 0 gives ConstantAllocationCost's closed form.
double GaussMarkovCost(const policy::DpPlant& plant, double rho, double p, int horizon, const GaussMarkovOptions& o);

/// GaussMarkovCost with its numerical error bound: the same refinement study as
/// SolveDpWithErrorBound (grid step halved, grid end x1.5 at the same step, quadrature nodes
/// doubled, each alone; bound 2 sum |delta|).
struct GaussMarkovStudy {
  double value = 0.0;
  double bound = 0.0;
  std::vector<DpRefinement> refinements;  ///< options left at their defaults (not used here)
  double seconds = 0.0;
};
GaussMarkovStudy GaussMarkovCostWithErrorBound(const policy::DpPlant& plant, double rho, double p, int horizon,
                                               const GaussMarkovOptions& o);

/// Nodes and weights (summing to 1) of the n-point Gauss-Hermite rule for N(0, 1).
void GaussHermiteNormal(int n, std::vector<double>* nodes, std::vector<double>* weights);

/// The rule for E f(h), h ~ Exp(rate): n bins of equal width 12 ln 2 / (n rate) in h, the last
/// one reaching to infinity, with three Gauss-Legendre points per bin in v = exp(-rate h)
/// (3 n nodes; weights summing to 1).
void FadingRule(int n, double rate, std::vector<double>* nodes, std::vector<double>* weights);

}  // namespace wcs::rl

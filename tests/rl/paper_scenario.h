#pragma once
// Scenario specs for the rl tests, built directly in C++ (no YAML), and the independent scalar
// formulas the tests compare against.

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "wcs/plants/plant.h"
#include "wcs/rl/scenario.h"

namespace wcs::rl::testing {

/// alpha_i = linspace(0.5, 2.0, m) of the paper (1/s).
inline std::vector<double> PaperAlphas(int m) {
  std::vector<double> a(m);
  for (int i = 0; i < m; ++i) a[i] = m == 1 ? 0.5 : 0.5 + 1.5 * i / (m - 1);
  return a;
}

/// One scalar plant dx/dt = alpha x + beta u with the paper's controller, noise and cost.
inline PlantSpec ScalarPlantSpec(const std::string& name, double alpha, double W = 1.0, double beta = 1.0) {
  PlantSpec p;
  p.name = name;
  p.plant = std::make_shared<plants::ScalarPlant>(alpha, beta);
  p.controller_Q = Matrix::Constant(1, 1, 1.0);
  p.controller_R = Matrix::Constant(1, 1, 0.1);
  p.process_noise = Matrix::Constant(1, 1, W);
  p.initial_covariance = Matrix::Constant(1, 1, 1.0);
  p.cost_Q = Matrix::Constant(1, 1, 1.0);
  p.fading_rate = 1.0;
  return p;
}

/// DESIGN.md's paper-noisy constants: 10 scalar plants, alpha = linspace(0.5, 2.0, 10), Ts = 0.1 s,
/// LQR Qc = 1, Rc = 0.1, W = 1, S0 = 1, Q = 1, lambda = 1, p_max = 3, observation variances 0.4,
/// discount 0.95, T_test = 40.
inline ScenarioSpec PaperNoisySpec() {
  ScenarioSpec s;
  s.name = "paper-noisy";
  s.sample_period = 0.1;
  s.dynamics = Dynamics::kLinear;
  s.p_max = 3.0;
  const std::vector<double> alphas = PaperAlphas(10);
  for (int i = 0; i < 10; ++i) s.plants.push_back(ScalarPlantSpec("plant" + std::to_string(i + 1), alphas[i]));
  s.observation_state_variance = 0.4;
  s.observation_fading_variance = 0.4;
  s.discount = 0.95;
  s.train_episodes = 300;
  s.train_horizon = 10;
  s.test_episodes = 2000;
  s.test_horizon = 40;
  return s;
}

/// Exact ZOH of dx/dt = alpha x + beta u: a = e^{alpha Ts}, b = (a - 1) / alpha * beta.
struct ScalarModel {
  double a, b, K;
};

/// Scalar discrete LQR in closed form (see tests/plants/lqr_test.cc for the derivation):
/// b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0, P the non-negative root, K = a b P / (r + b^2 P).
inline ScalarModel ScalarClosedLoop(double alpha, double Ts, double q = 1.0, double r = 0.1, double beta = 1.0) {
  ScalarModel m;
  m.a = std::exp(alpha * Ts);
  m.b = std::expm1(alpha * Ts) / alpha * beta;
  const double c = r - m.a * m.a * r - q * m.b * m.b;
  const double disc = std::sqrt(c * c + 4.0 * m.b * m.b * q * r);
  const double P = c > 0 ? 2.0 * q * r / (c + disc) : (-c + disc) / (2.0 * m.b * m.b);
  m.K = m.a * m.b * P / (r + m.b * m.b * P);
  return m;
}

}  // namespace wcs::rl::testing

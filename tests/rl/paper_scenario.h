#pragma once
// Independent scalar formulas the rl tests compare against, written from the paper's definitions
// (docs/model.md), not taken from the code under test. The scenarios themselves are
// rl::PaperScenario and rl::PaperPlant (wcs/rl/presets.h).

#include <cmath>
#include <vector>

namespace wcs::rl::testing {

/// alpha_i = linspace(0.5, 2.0, m) of the paper (1/s), 0.5 + 1.5 i / (m - 1): equal to
/// rl::PaperScenario's numpy formula to within one rounding.
inline std::vector<double> PaperAlphas(int m) {
  std::vector<double> a(m);
  for (int i = 0; i < m; ++i) a[i] = m == 1 ? 0.5 : 0.5 + 1.5 * i / (m - 1);
  return a;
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

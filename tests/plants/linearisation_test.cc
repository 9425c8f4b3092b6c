// plants::Linearise / LineariseNumerically against analytic Jacobians and the closed-form
// linearised cart-pole, and the order of the linearisation error along closed-loop trajectories.

#include "wcs/plants/linearisation.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/plants/cvode_integrator.h"
#include "wcs/plants/discretisation.h"
#include "wcs/plants/lqr.h"

namespace wcs::plants {
namespace {

using wcs::testing::RelativeError;

// Central differences with h ~ eps^(1/3): truncation ~h^2 |f'''| / 6 ~ 1e-11 |f'''| and rounding
// ~eps |f| / h ~ 4e-11 |f|; entries here are O(10), so 1e-8 relative has a wide margin but
// catches a wrong sign, a missing parameter or a one-sided difference (error ~h ~ 6e-6).
constexpr double kFiniteDifferenceRelTol = 1e-8;

struct PendulumPoint {
  std::string name;
  PendulumParams params;
  double theta, omega, tau;
};

void PrintTo(const PendulumPoint& c, std::ostream* os) { *os << c.name; }

class PendulumJacobian : public ::testing::TestWithParam<PendulumPoint> {};

TEST_P(PendulumJacobian, AnalyticMatchesCentralDifferences) {
  const PendulumPoint& c = GetParam();
  const PendulumPlant plant(c.params);
  Vector x(2), u(1);
  x << c.theta, c.omega;
  u << c.tau;
  const Linearisation analytic = Linearise(plant, x, u);
  const Linearisation numeric = LineariseNumerically(plant, x, u);
  EXPECT_TRUE(analytic.analytic);
  EXPECT_FALSE(numeric.analytic);
  EXPECT_LT(RelativeError(analytic.Ac, numeric.Ac), kFiniteDifferenceRelTol) << analytic.Ac << "\nvs\n" << numeric.Ac;
  EXPECT_LT(RelativeError(analytic.Bc, numeric.Bc), kFiniteDifferenceRelTol) << analytic.Bc << "\nvs\n" << numeric.Bc;
  // And both against the hand derivative of omega' = (g/l) sin th - b/(m l^2) omega + tau/(m l^2).
  const PendulumParams& p = c.params;
  const double ml2 = p.mass * p.length * p.length;
  Matrix Ac(2, 2), Bc(2, 1);
  Ac << 0, 1, p.g / p.length * std::cos(c.theta), -p.damping / ml2;
  Bc << 0, 1 / ml2;
  EXPECT_LT(RelativeError(numeric.Ac, Ac), kFiniteDifferenceRelTol);
  EXPECT_LT(RelativeError(numeric.Bc, Bc), kFiniteDifferenceRelTol);
}

INSTANTIATE_TEST_SUITE_P(
    Points, PendulumJacobian,
    ::testing::Values(PendulumPoint{"Upright", PendulumParams{}, 0.0, 0.0, 0.0},
                      PendulumPoint{"Tilted", PendulumParams{}, 0.7, -1.3, 0.4},
                      PendulumPoint{"Hanging", PendulumParams{}, 3.14159, 2.0, -5.0},
                      PendulumPoint{"LargeAngleOtherParams", PendulumParams{9.81, 0.5, 2.0, 0.3}, -2.2, 4.0, 1.0}),
    [](const ::testing::TestParamInfo<PendulumPoint>& param_info) { return param_info.param.name; });

// Linearised cart-pole at the upright equilibrium x = (0, 0, 0, 0), F = 0.
// With M = m_c + m_p, l = half length and to first order sin th ~ th, cos th ~ 1, th'^2 ~ 0:
//   theta'' = (g th - F / M) / (l D),   D = 4/3 - m_p / M
//   x''     = (F - m_p l theta'') / M
//           = F / M - m_p l (g th - F / M) / (M l D)
//           = -m_p g / (M D) th + (1 / M + m_p / (M^2 D)) F.
// So, with state (x, x', th, th'):
//   Ac = [[0, 1, 0, 0], [0, 0, -m_p g / (M D), 0], [0, 0, 0, 1], [0, 0, g / (l D), 0]]
//   Bc = [0, 1/M + m_p / (M^2 D), 0, -1 / (M l D)]'.
// (Equivalently theta'' = (M g th - F) / (l (4/3 M - m_p)), the textbook form.)
void CartPoleUprightClosedForm(const CartPoleParams& p, Matrix& Ac, Matrix& Bc) {
  const double M = p.cart_mass + p.pole_mass, l = p.half_length, D = 4.0 / 3.0 - p.pole_mass / M;
  Ac = Matrix::Zero(4, 4);
  Bc = Matrix::Zero(4, 1);
  Ac(0, 1) = 1.0;
  Ac(1, 2) = -p.pole_mass * p.g / (M * D);
  Ac(2, 3) = 1.0;
  Ac(3, 2) = p.g / (l * D);
  Bc(1, 0) = 1.0 / M + p.pole_mass / (M * M * D);
  Bc(3, 0) = -1.0 / (M * l * D);
}

}  // namespace

// In wcs::plants, beside CartPoleParams, so that argument-dependent lookup finds it.
void PrintTo(const CartPoleParams& p, std::ostream* os) {
  *os << "m_c " << p.cart_mass << " m_p " << p.pole_mass << " l " << p.half_length;
}

namespace {

class CartPoleLinearisation : public ::testing::TestWithParam<CartPoleParams> {};

TEST_P(CartPoleLinearisation, NumericalAtUprightMatchesClosedForm) {
  const CartPolePlant plant(GetParam());
  ASSERT_FALSE(plant.has_jacobian());
  const Linearisation lin = Linearise(plant);  // central differences: no analytic Jacobian
  EXPECT_FALSE(lin.analytic);
  Matrix Ac, Bc;
  CartPoleUprightClosedForm(GetParam(), Ac, Bc);
  EXPECT_LT(RelativeError(lin.Ac, Ac), kFiniteDifferenceRelTol) << lin.Ac << "\nexpected\n" << Ac;
  EXPECT_LT(RelativeError(lin.Bc, Bc), kFiniteDifferenceRelTol) << lin.Bc << "\nexpected\n" << Bc;
  // Standard parameters, spot value: theta'' / theta = 9.8 / (0.5 (4/3 - 0.1/1.1)) = 15.7756...
  if (GetParam().pole_mass == 0.1 && GetParam().half_length == 0.5) {
    EXPECT_NEAR(lin.Ac(3, 2), 9.8 / (0.5 * (4.0 / 3.0 - 0.1 / 1.1)), 1e-8);
  }
}

INSTANTIATE_TEST_SUITE_P(Params, CartPoleLinearisation,
                         ::testing::Values(CartPoleParams{}, CartPoleParams{9.81, 2.0, 0.5, 0.8}));

// ---------------------------------------------------------------------------------------------
// Order of the linearisation error.
//
// For a smooth f with f(x*, u*) = 0, the closed-loop nonlinear trajectory from x* + a v is
// x(t; a) = x* + a x1(t) + a^2 x2(t) + a^3 x3(t) + ..., and the linearised model reproduces a x1
// exactly, so the difference is O(a^2) in general. When f is odd about the operating point,
// f(x* - d, u* - v) = -f(x* + d, u* + v) (the pendulum and the cart-pole about upright: sin is
// odd, cos and th'^2 are even in the right places), x(t; -a) - x* = -(x(t; a) - x*), so every even
// term vanishes and the difference is O(a^3). The test fits the slope of log(max error) against
// log(a) and checks the order predicted for each case: 3 for the pendulum upright and 2 for the
// pendulum held tilted by a constant torque (where sin has an even Taylor term about theta*).

struct OrderCase {
  std::string name;
  std::function<std::unique_ptr<Plant>()> make;
  Vector x_op, u_op;  // the equilibrium used (need not be the plant's own)
  Vector direction;   // x0 = x* + a direction
  double expected_order;
};

// The slope estimate uses amplitudes a = 0.2 .. 0.025; higher-order terms bias it by a few
// hundredths, so +-0.2 separates order 2 from order 3 cleanly.
constexpr double kOrderTol = 0.2;

double FitSlope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

void PrintTo(const OrderCase& c, std::ostream* os) { *os << c.name << ", order " << c.expected_order; }

class LinearisationError : public ::testing::TestWithParam<OrderCase> {};

TEST_P(LinearisationError, ShrinksWithThePredictedOrderOfTheAmplitude) {
  const OrderCase& c = GetParam();
  const std::unique_ptr<Plant> plant = c.make();
  const int n = plant->state_dim(), q = plant->input_dim();
  ASSERT_LT(plant->Evaluate(c.x_op, c.u_op).norm(), 1e-12) << "not an equilibrium";
  constexpr double kTs = 0.05;
  constexpr int kSteps = 20;  // 1 s
  const Linearisation lin = Linearise(*plant, c.x_op, c.u_op);
  const Discretisation d = DiscretiseZoh(lin.Ac, lin.Bc, kTs);
  const LqrSolution lqr = SolveDiscreteLqr(d.A, d.B, Matrix::Identity(n, n), 0.1 * Matrix::Identity(q, q));
  IntegratorOptions tight;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;
  tight.max_steps = 100000;
  CvodeIntegrator integrator(*plant, c.name, tight);

  const std::vector<double> amplitudes = {0.2, 0.1, 0.05, 0.025};
  std::vector<double> log_a, log_err;
  for (double a : amplitudes) {
    Vector x = c.x_op + a * c.direction;       // nonlinear, absolute state
    Vector dev = a * c.direction;              // linearised, deviation from x*
    double max_err = 0.0;
    for (int k = 0; k < kSteps; ++k) {
      const Vector u = c.u_op - lqr.K * (x - c.x_op);
      const Vector du = -lqr.K * dev;
      integrator.Integrate(k * kTs, kTs, u.data(), x.data());
      dev = d.A * dev + d.B * du;
      max_err = std::max(max_err, (x - c.x_op - dev).cwiseAbs().maxCoeff());
    }
    ASSERT_GT(max_err, 1e-9) << "error too small to be above integrator noise at a = " << a;
    log_a.push_back(std::log(a));
    log_err.push_back(std::log(max_err));
    std::printf("[ measure  ] %s: a = %.3f  max |x_nl - x_lin| = %.4e\n", c.name.c_str(), a, max_err);
  }
  const double slope = FitSlope(log_a, log_err);
  std::printf("[ measure  ] %s: fitted order %.4f (expected %.0f)\n", c.name.c_str(), slope, c.expected_order);
  EXPECT_NEAR(slope, c.expected_order, kOrderTol);
}

std::vector<OrderCase> OrderCases() {
  std::vector<OrderCase> cases;
  const PendulumParams pp{};
  Vector dir2(2);
  dir2 << 1.0, 0.5;
  cases.push_back({"PendulumUpright", [pp] { return std::make_unique<PendulumPlant>(pp); }, Vector::Zero(2),
                   Vector::Zero(1), dir2, 3.0});
  // Held at theta* = 0.4 rad by tau* = -m g l sin(theta*) (omega' = 0 there).
  const double theta_star = 0.4;
  Vector x_tilt(2), u_tilt(1);
  x_tilt << theta_star, 0.0;
  u_tilt << -pp.mass * pp.g * pp.length * std::sin(theta_star);
  cases.push_back({"PendulumTiltedByConstantTorque", [pp] { return std::make_unique<PendulumPlant>(pp); }, x_tilt,
                   u_tilt, dir2, 2.0});
  Vector dir4(4);
  dir4 << 0.5, 0.0, 1.0, 0.5;
  cases.push_back({"CartPoleUpright", [] { return std::make_unique<CartPolePlant>(CartPoleParams{}); },
                   Vector::Zero(4), Vector::Zero(1), dir4, 3.0});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Plants, LinearisationError, ::testing::ValuesIn(OrderCases()),
                         [](const ::testing::TestParamInfo<OrderCase>& param_info) { return param_info.param.name; });

TEST(Linearise, UsesTheOperatingPointOfThePlant) {
  // The pendulum's operating point is upright: Ac(1, 0) = +g / l (unstable), not -g / l.
  const PendulumPlant plant(PendulumParams{});
  const Linearisation lin = Linearise(plant);
  EXPECT_NEAR(lin.Ac(1, 0), 9.81, 1e-12);
  EXPECT_NEAR(lin.Ac(1, 1), -0.1, 1e-12);
  EXPECT_NEAR(lin.Bc(1, 0), 1.0, 1e-12);
}

}  // namespace
}  // namespace wcs::plants

// plants::CvodeIntegrator against independent references: classical fourth-order Runge-Kutta
// with a tiny fixed step on equations re-typed here from their documentation in plants/plant.h,
// and the matrix exponential for a linear plant.

#include "wcs/plants/cvode_integrator.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"

namespace wcs::plants {
namespace {

using Rhs = std::function<void(const Vector& x, double u, Vector& dx)>;

// RK4 step used for the references. Its global error is O(h^4): with h = 1e-5 s and derivatives
// of order 10 the truncation error is ~1e-18, far below round-off (~1e-13 after 1e5 steps).
constexpr double kRk4Step = 1e-5;
// CVODE at rtol 1e-11 / atol 1e-13 keeps the global error of an O(1) state over 1 s near 1e-9;
// 1e-7 is the acceptance bound of the brief and still fails for any wrong equation, input
// hold or restart bug (those give errors of order 1e-3 and more).
constexpr double kTrajectoryTol = 1e-7;

IntegratorOptions TightOptions(IntegratorOptions::Method method) {
  IntegratorOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  o.max_steps = 100000;
  o.method = method;
  return o;
}

// Integrates over [0, dt] with u held, with a fixed number of RK4 steps of size <= kRk4Step, so
// each interval restarts exactly at its boundary (the input is discontinuous there).
Vector Rk4Interval(const Rhs& f, Vector x, double u, double dt) {
  const int steps = static_cast<int>(std::ceil(dt / kRk4Step - 1e-9));
  const double h = dt / steps;
  const Eigen::Index n = x.size();
  Vector k1(n), k2(n), k3(n), k4(n);
  for (int s = 0; s < steps; ++s) {
    f(x, u, k1);
    f(x + 0.5 * h * k1, u, k2);
    f(x + 0.5 * h * k2, u, k3);
    f(x + h * k3, u, k4);
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

// Pendulum of plants/plant.h with default parameters, re-typed:
//   theta' = omega,  omega' = (g / l) sin(theta) - b / (m l^2) omega + tau / (m l^2).
void PendulumReference(const Vector& x, double u, Vector& dx) {
  const double g = 9.81, l = 1.0, m = 1.0, b = 0.1;
  dx.resize(2);
  dx[0] = x[1];
  dx[1] = g / l * std::sin(x[0]) - b / (m * l * l) * x[1] + u / (m * l * l);
}

// Cart-pole of plants/plant.h (Florian 2007, frictionless) with standard parameters, re-typed:
//   theta'' = (g sin th - cos th (F + m_p l th'^2 sin th) / M) / (l (4/3 - m_p cos^2 th / M))
//   x''     = (F + m_p l (th'^2 sin th - theta'' cos th)) / M
void CartPoleReference(const Vector& x, double u, Vector& dx) {
  const double g = 9.8, mc = 1.0, mp = 0.1, l = 0.5, M = mc + mp;
  const double th = x[2], w = x[3], s = std::sin(th), c = std::cos(th);
  const double thdd = (g * s - c * (u + mp * l * w * w * s) / M) / (l * (4.0 / 3.0 - mp * c * c / M));
  const double xdd = (u + mp * l * (w * w * s - thdd * c)) / M;
  dx.resize(4);
  dx << x[1], xdd, w, thdd;
}

// Piecewise-constant input sequence, changing sign and size every interval.
double InputAt(int k, double scale) { return scale * (std::sin(1.3 * k + 0.4) - 0.3 * std::cos(2.9 * k)); }

struct ReferenceCase {
  std::string name;
  std::function<std::unique_ptr<Plant>()> make;
  Rhs reference;
  Vector x0;
  double input_scale;
};

struct IntegratorCase {
  ReferenceCase plant;
  IntegratorOptions::Method method;
};

std::vector<IntegratorCase> IntegratorCases() {
  Vector pend0(2), cart0(4);
  pend0 << 0.3, 0.0;
  cart0 << 0.0, 0.0, 0.2, 0.0;
  const ReferenceCase pendulum{"Pendulum", [] { return std::make_unique<PendulumPlant>(PendulumParams{}); },
                               PendulumReference, pend0, 2.0};
  const ReferenceCase cartpole{"CartPole", [] { return std::make_unique<CartPolePlant>(CartPoleParams{}); },
                               CartPoleReference, cart0, 3.0};
  std::vector<IntegratorCase> cases;
  for (const auto& p : {pendulum, cartpole})
    for (auto m : {IntegratorOptions::Method::kBdf, IntegratorOptions::Method::kAdams}) cases.push_back({p, m});
  return cases;
}

void PrintTo(const IntegratorCase& c, std::ostream* os) {
  *os << c.plant.name << (c.method == IntegratorOptions::Method::kBdf ? " BDF" : " Adams");
}

std::string CaseName(const ::testing::TestParamInfo<IntegratorCase>& param_info) {
  return param_info.param.plant.name +
         (param_info.param.method == IntegratorOptions::Method::kBdf ? "Bdf" : "Adams");
}

class CvodeIntegratorAgainstRk4 : public ::testing::TestWithParam<IntegratorCase> {};

TEST_P(CvodeIntegratorAgainstRk4, PiecewiseConstantInputTrajectoryAgrees) {
  const IntegratorCase& c = GetParam();
  const std::unique_ptr<Plant> plant = c.plant.make();
  CvodeIntegrator integrator(*plant, c.plant.name, TightOptions(c.method));
  constexpr int kIntervals = 20;
  constexpr double kDt = 0.05;
  Vector x = c.plant.x0, ref = c.plant.x0;
  double max_err = 0.0, max_state = 0.0;
  for (int k = 0; k < kIntervals; ++k) {
    const double u = InputAt(k, c.plant.input_scale);
    integrator.Integrate(k * kDt, kDt, &u, x.data());
    ref = Rk4Interval(c.plant.reference, ref, u, kDt);
    max_err = std::max(max_err, (x - ref).cwiseAbs().maxCoeff());
    max_state = std::max(max_state, ref.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_err, kTrajectoryTol);
  // The trajectory must actually go somewhere, or agreement would prove little.
  EXPECT_GT((ref - c.plant.x0).norm(), 0.1);
  EXPECT_GT(integrator.stats().steps, kIntervals);
  std::printf("[ measure  ] %s: max |x_cvode - x_rk4| = %.3e over 1 s (max |x| %.3f), %ld CVODE steps\n",
              CaseName({c, 0}).c_str(), max_err, max_state, integrator.stats().steps);
}

INSTANTIATE_TEST_SUITE_P(Plants, CvodeIntegratorAgainstRk4, ::testing::ValuesIn(IntegratorCases()), CaseName);

TEST(CvodeIntegrator, LinearPlantOverOneIntervalMatchesMatrixExponential) {
  // x(Ts) = top rows of exp([[Ac, Bc], [0, 0]] Ts) [x0; u].
  Matrix Ac(3, 3), Bc(3, 2);
  Ac << 0.5, 1.0, 0.0, 0.0, -1.0, 2.0, 1.0, 0.0, 0.3;
  Bc << 1.0, 0.0, 0.0, 1.0, 1.0, -0.5;
  const LinearPlant plant(Ac, Bc);
  Vector x0(3), u(2);
  x0 << 0.7, -1.2, 0.4;
  u << 1.5, -0.8;
  const double Ts = 0.25;
  Matrix M = Matrix::Zero(5, 5);
  M.topLeftCorner(3, 3) = Ac;
  M.topRightCorner(3, 2) = Bc;
  Vector z(5);
  z << x0, u;
  const Vector expected = ((M * Ts).exp() * z).head(3);
  for (auto method : {IntegratorOptions::Method::kBdf, IntegratorOptions::Method::kAdams}) {
    CvodeIntegrator integrator(plant, "linear", TightOptions(method));
    Vector x = x0;
    integrator.Integrate(2.0, Ts, u.data(), x.data());  // nonzero t0: time must not matter
    // One interval at rtol 1e-11: the relative error is a small multiple of rtol.
    constexpr double kOneIntervalRelTol = 1e-9;
    EXPECT_LT(wcs::testing::RelativeError(x, expected), kOneIntervalRelTol)
        << "method " << static_cast<int>(method) << ": " << x.transpose() << " vs " << expected.transpose();
  }
}

TEST(CvodeIntegrator, DefaultOptionsReachTheirDocumentedAccuracy) {
  // Defaults rtol 1e-8 / atol 1e-10: over one 0.1 s interval of the pendulum the error must be
  // of the order of rtol, not of a loose default; 1e-6 allows CVODE's usual factor of 10-100.
  constexpr double kDefaultTol = 1e-6;
  const PendulumPlant plant(PendulumParams{});
  CvodeIntegrator integrator(plant, "pendulum");
  Vector x(2);
  x << 0.3, -0.2;
  const double u = 0.7;
  const Vector ref = Rk4Interval(PendulumReference, x, u, 0.1);
  integrator.Integrate(0.0, 0.1, &u, x.data());
  EXPECT_LT((x - ref).cwiseAbs().maxCoeff(), kDefaultTol);
}

// Right-hand side that becomes NaN once x[0] passes a threshold (immediately when it is <= 0).
class NanPlant : public Plant {
 public:
  explicit NanPlant(double threshold) : threshold_(threshold) {
    SetOperatingPoint(Vector::Zero(1), Vector::Zero(1));
  }
  std::string model() const override { return "nan"; }
  int state_dim() const override { return 1; }
  int input_dim() const override { return 1; }
  void Rhs(const double* x, const double*, double* dx) const override {
    dx[0] = x[0] < threshold_ ? 1.0 : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  double threshold_;
};

class CvodeIntegratorNan : public ::testing::TestWithParam<double> {};

TEST_P(CvodeIntegratorNan, ThrowsNumericalErrorNamingPlantAndFlag) {
  const NanPlant plant(GetParam());
  CvodeIntegrator integrator(plant, "reactor-7");
  double x = 0.0;
  const double u = 0.0;
  try {
    integrator.Integrate(0.0, 1.0, &u, &x);
    FAIL() << "expected wcs::NumericalError, x reached " << x;
  } catch (const wcs::NumericalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("reactor-7"), std::string::npos) << msg;
    EXPECT_NE(msg.find("CV_"), std::string::npos) << "no CVODE flag name in: " << msg;
    EXPECT_NE(msg.find("flag -"), std::string::npos) << "no CVODE flag value in: " << msg;
    std::printf("[ measure  ] message: %s\n", msg.c_str());
  }
}

// 0: NaN at the very first evaluation; 0.5: NaN half-way through the interval.
INSTANTIATE_TEST_SUITE_P(Thresholds, CvodeIntegratorNan, ::testing::Values(0.0, 0.5));

TEST(CvodeIntegrator, NonFiniteInitialStateThrowsNumericalErrorNamingPlant) {
  const PendulumPlant plant(PendulumParams{});
  CvodeIntegrator integrator(plant, "arm");
  double x[2] = {std::numeric_limits<double>::infinity(), 0.0};
  const double u = 0.0;
  try {
    integrator.Integrate(0.0, 0.1, &u, x);
    FAIL() << "expected wcs::NumericalError";
  } catch (const wcs::NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("arm"), std::string::npos) << e.what();
  }
}

TEST(CvodeIntegrator, MovedIntegratorGivesTheSameResultAsAFreshOne) {
  const PendulumPlant plant(PendulumParams{});
  CvodeIntegrator a(plant, "pendulum");
  CvodeIntegrator moved(std::move(a));
  CvodeIntegrator fresh(plant, "pendulum");
  double x1[2] = {0.3, 0.1}, x2[2] = {0.3, 0.1};
  const double u = -0.4;
  for (int k = 0; k < 5; ++k) {
    moved.Integrate(0.1 * k, 0.1, &u, x1);
    fresh.Integrate(0.1 * k, 0.1, &u, x2);
  }
  EXPECT_EQ(x1[0], x2[0]);
  EXPECT_EQ(x1[1], x2[1]);
  EXPECT_EQ(&moved.plant(), &plant);
}

TEST(IntegratorOptions, ValidateRejectsOutOfRangeSettings) {
  IntegratorOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.rtol = 0.0;
  EXPECT_THROW(o.Validate(), wcs::InputError);
  o = IntegratorOptions{};
  o.atol = -1.0;
  EXPECT_THROW(o.Validate(), wcs::InputError);
  o = IntegratorOptions{};
  o.max_steps = 0;
  EXPECT_THROW(o.Validate(), wcs::InputError);
  const PendulumPlant plant(PendulumParams{});
  o = IntegratorOptions{};
  o.rtol = 2.0;
  EXPECT_THROW(CvodeIntegrator(plant, "p", o), wcs::InputError);
}

}  // namespace
}  // namespace wcs::plants

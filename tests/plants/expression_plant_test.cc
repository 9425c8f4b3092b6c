// plants::ExpressionPlant against independent references: the built-in pendulum and cart-pole
// (C++ code written separately), the matrix exponential of a linear system, central differences
// for the Jacobian expressions; evaluation from several threads at once; no allocation per call;
// and the errors of bad models, with the field and entry they name.

#include "wcs/plants/expression_plant.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include <unsupported/Eigen/MatrixFunctions>

#include "tests/support/test_support.h"
#include "wcs/plants/cvode_integrator.h"
#include "wcs/plants/discretisation.h"
#include "wcs/plants/linearisation.h"
#include "wcs/plants/lqr.h"

#if defined(__GNUC__) && !defined(__clang__)
// The replacement pair below is malloc/free on both sides; GCC cannot see that through inlining.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

// Counts every operator new of the process (muparser's included: a replaced global operator new
// serves shared libraries too), to show that Rhs and Jacobian do not allocate.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace wcs::plants {
namespace {

using wcs::testing::RelativeError;

ExpressionModel PendulumModel(bool with_jacobian) {
  ExpressionModel m;
  m.states = {"theta", "omega"};
  m.inputs = {"torque"};
  m.params = {{"g", 9.81}, {"l", 1.3}, {"m", 0.7}, {"b", 0.1}};
  m.f = {"omega", "g/l*sin(theta) - b/(m*l^2)*omega + torque/(m*l^2)"};
  if (with_jacobian) {
    m.dfdx = {{"0", "1"}, {"g/l*cos(theta)", "-b/(m*l^2)"}};
    m.dfdu = {{"0"}, {"1/(m*l^2)"}};
  }
  return m;
}

PendulumPlant BuiltInPendulum() { return PendulumPlant({9.81, 1.3, 0.7, 0.1}); }

// Integrates 60 sample intervals of 0.05 s from a large swing (1 rad, far from linear) with an
// input that changes at every interval; returns the states at the sample instants.
Matrix Trajectory(const Plant& plant) {
  CvodeIntegrator integ(plant, "p");
  Vector x(2);
  x << 1.0, -0.5;
  Matrix out(2, 61);
  out.col(0) = x;
  for (int k = 0; k < 60; ++k) {
    const double u = 2.0 * std::sin(0.37 * k);
    integ.Integrate(0.05 * k, 0.05, &u, x.data());
    out.col(k + 1) = x;
  }
  return out;
}

TEST(ExpressionPlant, PendulumTrajectoryMatchesTheBuiltInPendulum) {
  const PendulumPlant builtin = BuiltInPendulum();
  const Matrix ref = Trajectory(builtin);
  for (bool jac : {true, false}) {
    SCOPED_TRACE(jac ? "with Jacobian expressions" : "with CVODE's difference-quotient Jacobian");
    const ExpressionPlant expr(PendulumModel(jac), "pend");
    const Matrix got = Trajectory(expr);
    const double diff = (got - ref).cwiseAbs().maxCoeff();
    {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.3g", diff);
      RecordProperty(jac ? "max_diff_with_jacobian" : "max_diff_without_jacobian", buf);
    }
    EXPECT_LT(diff, 1e-9) << "max |x_expr - x_builtin| over 60 intervals";
    EXPECT_GT(ref.row(0).cwiseAbs().maxCoeff(), 0.9);  // the swing is large: sin(theta) != theta
  }
}

TEST(ExpressionPlant, RhsMatchesTheBuiltInPendulumAndCartPoleEverywhere) {
  const PendulumPlant pend = BuiltInPendulum();
  const ExpressionPlant epend(PendulumModel(false), "pend");
  const CartPolePlant cart({9.8, 1.2, 0.15, 0.45});
  ExpressionModel cm;
  cm.states = {"pos", "vel", "th", "thd"};
  cm.inputs = {"F"};
  cm.params = {{"g", 9.8}, {"mc", 1.2}, {"mp", 0.15}, {"l", 0.45}};
  // The same equations as CartPolePlant, written independently in muparser syntax.
  const std::string thdd =
      "(g*sin(th) - cos(th)*(F + mp*l*thd^2*sin(th))/(mc+mp)) / (l*(4/3 - mp*cos(th)^2/(mc+mp)))";
  cm.f = {"vel", "(F + mp*l*thd^2*sin(th))/(mc+mp) - mp*l*(" + thdd + ")*cos(th)/(mc+mp)", "thd", thdd};
  const ExpressionPlant ecart(cm, "cart");
  EXPECT_FALSE(ecart.is_linear());
  for (int k = 0; k < 50; ++k) {
    Vector x2(2), u(1), x4(4);
    x2 << std::sin(1.1 * k) * 3, std::cos(0.7 * k) * 5;
    x4 << std::sin(0.3 * k), std::cos(0.9 * k) * 2, std::sin(1.7 * k) * 2, std::cos(2.3 * k) * 4;
    u << 10 * std::sin(0.5 * k);
    EXPECT_LT(RelativeError(epend.Evaluate(x2, u), pend.Evaluate(x2, u)), 1e-13);
    EXPECT_LT(RelativeError(ecart.Evaluate(x4, u), cart.Evaluate(x4, u)), 1e-12);
  }
}

TEST(ExpressionPlant, LinearisationDiscretisationAndLqrGainMatchTheBuiltInPendulum) {
  const PendulumPlant builtin = BuiltInPendulum();
  const Linearisation ref = Linearise(builtin);
  Matrix Q(2, 2), R(1, 1);
  Q << 1, 0, 0, 0.1;
  R << 0.1;
  const Discretisation dref = DiscretiseZoh(ref.Ac, ref.Bc, 0.05);
  const Matrix Kref = SolveDiscreteLqr(dref.A, dref.B, Q, R).K;
  for (bool jac : {true, false}) {
    SCOPED_TRACE(jac ? "Jacobian expressions" : "central differences");
    const ExpressionPlant expr(PendulumModel(jac), "pend");
    const Linearisation lin = Linearise(expr);
    EXPECT_EQ(lin.analytic, jac);
    // Central differences: O(eps^(2/3)) ~ 4e-11 relative (plants/linearisation.h).
    const double tol = jac ? 1e-15 : 1e-9;
    EXPECT_LT(RelativeError(lin.Ac, ref.Ac), tol);
    EXPECT_LT(RelativeError(lin.Bc, ref.Bc), tol);
    const Discretisation d = DiscretiseZoh(lin.Ac, lin.Bc, 0.05);
    EXPECT_LT(RelativeError(d.A, dref.A), 1e-9);
    EXPECT_LT(RelativeError(d.B, dref.B), 1e-9);
    EXPECT_LT(RelativeError(SolveDiscreteLqr(d.A, d.B, Q, R).K, Kref), 1e-8);
  }
}

TEST(ExpressionPlant, JacobianExpressionsAgreeWithCentralDifferencesAwayFromTheOperatingPoint) {
  const ExpressionPlant expr(PendulumModel(true), "pend");
  ASSERT_TRUE(expr.has_jacobian());
  for (int k = 0; k < 20; ++k) {
    Vector x(2), u(1);
    x << 2.5 * std::sin(0.9 * k), 3 * std::cos(1.3 * k);
    u << std::sin(2.1 * k);
    Matrix Jx, Ju;
    expr.Jacobian(x.data(), u.data(), Jx, Ju);
    const Linearisation num = LineariseNumerically(expr, x, u);
    EXPECT_LT((Jx - num.Ac).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((Ju - num.Bc).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(ExpressionPlant, LinearSystemAsExpressionsMatchesTheMatrixExponentialZoh) {
  // Three states, two inputs, unstable and coupled (tests/plants/discretisation_test.cc), with a
  // nonzero operating point: f = Ac (x - x*) + Bc (u - u*).
  Matrix Ac(3, 3), Bc(3, 2);
  Ac << 0.5, 1.0, 0.0, 0.0, -1.0, 2.0, 1.0, 0.0, 0.3;
  Bc << 1.0, 0.0, 0.0, 1.0, 1.0, -0.5;
  ExpressionModel m;
  m.states = {"x1", "x2", "x3"};
  m.inputs = {"u1", "u2"};
  m.params = {{"a", 0.5}, {"c", 0.3}};
  m.f = {"a*(x1-1) + (x2+2) + (u1-0.25)", "-(x2+2) + 2*x3 + u2", "(x1-1) + c*x3 + (u1-0.25) - 0.5*u2"};
  m.x_op = Vector(3);
  m.x_op << 1, -2, 0;
  m.u_op = Vector(2);
  m.u_op << 0.25, 0;
  const ExpressionPlant expr(m, "lin");
  EXPECT_TRUE(expr.is_linear());
  const Linearisation lin = Linearise(expr);
  EXPECT_LT(RelativeError(lin.Ac, Ac), 1e-9);
  EXPECT_LT(RelativeError(lin.Bc, Bc), 1e-9);
  const double Ts = 0.1;
  Matrix M = Matrix::Zero(5, 5);
  M.topLeftCorner(3, 3) = Ac;
  M.topRightCorner(3, 2) = Bc;
  const Matrix E = (M * Ts).exp();
  const Discretisation d = DiscretiseZoh(lin.Ac, lin.Bc, Ts);
  EXPECT_LT(RelativeError(d.A, E.topLeftCorner(3, 3)), 1e-9);
  EXPECT_LT(RelativeError(d.B, E.topRightCorner(3, 2)), 1e-9);
  // And CVODE on the expressions over one period (deviation form) gives A dx + B du.
  Vector x = m.x_op, dx(3), du(2);
  dx << 0.1, -0.2, 0.05;
  du << 0.3, -0.1;
  x += dx;
  const Vector u = m.u_op + du;
  CvodeIntegrator integ(expr, "lin", {1e-12, 1e-14, 20000, IntegratorOptions::Method::kBdf});
  integ.Integrate(0.0, Ts, u.data(), x.data());
  EXPECT_LT(RelativeError(x - m.x_op, E.topLeftCorner(3, 3) * dx + E.topRightCorner(3, 2) * du), 1e-9);
}

TEST(ExpressionPlant, OnlyAffineExpressionsAreLinear) {
  EXPECT_FALSE(ExpressionPlant(PendulumModel(false), "p").is_linear());
  ExpressionModel m;
  m.states = {"x"};
  m.inputs = {"u"};
  for (const char* f : {"x^3 + u", "x*u", "abs(x) + u", "x + u^2", "sqrt(x+1) - 1 + u"}) {
    m.f = {f};
    EXPECT_FALSE(ExpressionPlant(m, "p").is_linear()) << f;
  }
  for (const char* f : {"2*x - u", "-x/3 + u*_pi"}) {
    m.f = {f};
    EXPECT_TRUE(ExpressionPlant(m, "p").is_linear()) << f;
  }
}

// Results of Rhs at 2000 points, evaluated by `threads` threads at once (std::thread, outside
// OpenMP, so they all start at the same slot and must find free ones).
std::vector<double> EvaluateConcurrently(const Plant& plant, int threads) {
  const int points = 2000;
  std::vector<double> out(2 * points);
  auto work = [&](int t) {
    for (int rep = 0; rep < 20; ++rep)
      for (int k = t; k < points; k += threads) {
        const double x[2] = {std::sin(0.01 * k) * 3, std::cos(0.02 * k)};
        const double u = std::sin(0.03 * k);
        plant.Rhs(x, &u, &out[static_cast<std::size_t>(2 * k)]);
      }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work, t);
  for (auto& th : pool) th.join();
  return out;
}

TEST(ExpressionPlant, ConcurrentEvaluationGivesTheSameResultsAsOneThread) {
  const ExpressionPlant expr(PendulumModel(true), "pend");
  const std::vector<double> one = EvaluateConcurrently(expr, 1);
  EXPECT_EQ(EvaluateConcurrently(expr, 2), one);
  EXPECT_EQ(EvaluateConcurrently(expr, 4), one);
  // And the same from OpenMP threads, each on its own slot.
  const int points = 2000;
  std::vector<double> omp(2 * points);
#pragma omp parallel for num_threads(2) schedule(dynamic, 7)
  for (int k = 0; k < points; ++k) {
    const double x[2] = {std::sin(0.01 * k) * 3, std::cos(0.02 * k)};
    const double u = std::sin(0.03 * k);
    expr.Rhs(x, &u, &omp[static_cast<std::size_t>(2 * k)]);
  }
  EXPECT_EQ(omp, one);
}

TEST(ExpressionPlant, RhsAndJacobianDoNotAllocate) {
  const ExpressionPlant expr(PendulumModel(true), "pend");
  double x[2] = {0.3, -0.1}, u = 0.2, dx[2];
  Matrix Jx(2, 2), Ju(2, 1);
  expr.Rhs(x, &u, dx);  // slot 0 was compiled by the constructor; this is not a warm-up
  const long before = g_allocations.load();
  double sum = 0;
  for (int k = 0; k < 1000; ++k) {
    x[0] = 1e-3 * k;
    expr.Rhs(x, &u, dx);
    expr.Jacobian(x, &u, Jx, Ju);
    sum += dx[1] + Jx(1, 0);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

// ---------------------------------------------------------------------------------------------
// Errors: which field and entry, and what the message says.

struct BadCase {
  std::string name;
  ExpressionModel model;
  std::string field;
  int row;
  int col;
  std::string message;  // a substring
};

ExpressionModel Base() { return PendulumModel(false); }

std::vector<BadCase> BadCases() {
  std::vector<BadCase> c;
  ExpressionModel m;
  m = Base(); m.f[1] = "g/l*sin(x)";
  c.push_back({"UnknownName", m, "f", 1, -1, "in \"g/l*sin(x)\" at character 9: unknown name 'x'"});
  m = Base(); m.f[1] = "g/l*sin(theta";
  c.push_back({"MissingParenthesis", m, "f", 1, -1, "missing parenthesis"});
  m = Base(); m.f[0] = "omega +";
  c.push_back({"DanglingOperator", m, "f", 0, -1, "in \"omega +\" at the end: unexpected end of expression"});
  m = Base(); m.f.pop_back();
  c.push_back({"TooFewExpressions", m, "f", -1, -1, "expected 2 expressions (one per state: theta, omega), got 1"});
  m = Base(); m.inputs = {"omega"};
  c.push_back({"DuplicateName", m, "inputs", 0, -1, "got 'omega' again (already a state)"});
  m = Base(); m.params[0].first = "sin";
  c.push_back({"ReservedName", m, "params", 0, -1, "'sin', which is a muparser built-in"});
  m = Base(); m.states[0] = "2theta";
  c.push_back({"BadIdentifier", m, "states", 0, -1, "got '2theta'"});
  m = Base(); m.states.clear(); m.f.clear();
  c.push_back({"NoStates", m, "states", -1, -1, "expected at least one state name"});
  m = Base(); m.f[0] = "omega = 1";
  c.push_back({"Assignment", m, "f", 0, -1, "at character 7: expected an expression, got an assignment"});
  m = Base(); m.f[0] = "omega, theta";
  c.push_back({"CommaList", m, "f", 0, -1, "expected one expression, got 2"});
  m = Base(); m.f[0] = "omega/theta";
  c.push_back({"NonFiniteAtOperatingPoint", m, "f", 0, -1, "is nan at the operating point (theta = 0, omega = 0, torque = 0)"});
  m = Base(); m.f[0] = "omega + 1";
  c.push_back({"NotAnEquilibrium", m, "operating_point", -1, -1, "got f[0] = \"omega + 1\" = 1"});
  m = PendulumModel(true); m.dfdx[1][0] = "g/l";
  c.push_back({"WrongJacobian", m, "jacobian.dfdx", 1, 0, "expected d f[1] / d theta, got \"g/l\""});
  m = PendulumModel(true); m.dfdu[1] = {"1", "2"};
  c.push_back({"JacobianRowTooLong", m, "jacobian.dfdu", 1, -1, "expected 1 entries (one per input: torque), got 2"});
  m = PendulumModel(true); m.dfdu.clear();
  c.push_back({"JacobianHalf", m, "jacobian", -1, -1, "expected both dfdx and dfdu"});
  m = Base(); m.x_op = Vector::Zero(3);
  c.push_back({"OperatingPointSize", m, "operating_point.x", -1, -1, "expected 2 values (one per state), got 3"});
  return c;
}

class ExpressionPlantBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(ExpressionPlantBad, ThrowsExpressionErrorNamingTheEntry) {
  const BadCase& b = GetParam();
  try {
    const ExpressionPlant p(b.model, "my_pendulum");
    FAIL() << "no error";
  } catch (const ExpressionError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("plant 'my_pendulum': ", 0), 0u) << msg;
    EXPECT_NE(msg.find(b.message), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_EQ(e.field(), b.field) << msg;
    EXPECT_EQ(e.row(), b.row) << msg;
    EXPECT_EQ(e.col(), b.col) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, ExpressionPlantBad, ::testing::ValuesIn(BadCases()),
                         [](const ::testing::TestParamInfo<BadCase>& i) { return i.param.name; });

}  // namespace
}  // namespace wcs::plants

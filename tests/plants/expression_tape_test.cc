// plants/expression_tape.h against muparser's own interpreter (the reference: the tape is a
// translation of its bytecode, so every result must be the interpreter's, to the bit, apart from
// the block sine and cosine, which are glibc's vector routines within a few ulp), and the
// expression plant's batched right-hand side against its per-copy Rhs.

#include "plants/expression_tape.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <muParser.h>

#include "wcs/plants/plant.h"
#include "wcs/plants/expression_plant.h"

namespace wcs::plants {
namespace {

using detail::ExpressionTape;

bool SameBits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  std::uint64_t x, y;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  return x == y;
}

struct Case {
  std::string expr;
  bool transcendental_blocks;  // uses sin or cos: compare to a few ulp instead of to the bit
};

// Evaluates `expr` (variables x, y, u; constants k = 0.7, c = -2) with muparser at every point,
// and with the tape over all points at once, strided as the integrator strides its columns.
void ExpectTapeMatchesInterpreter(const Case& tc, int points) {
  SCOPED_TRACE(tc.expr);
  double vars[3] = {0.0, 0.0, 0.0};
  mu::Parser p;
  p.DefineVar("x", &vars[0]);
  p.DefineVar("y", &vars[1]);
  p.DefineVar("u", &vars[2]);
  p.DefineConst("k", 0.7);
  p.DefineConst("c", -2.0);
  p.SetExpr(tc.expr);
  int results = 0;
  p.Eval(results);
  const ExpressionTape tape = ExpressionTape::Compile(p, vars, 3);
  ASSERT_TRUE(tape.valid());
  ASSERT_EQ(tape.outputs(), results);

  // Points: states (x, y) in columns of stride 5, inputs u in columns of stride 3; special
  // values first, then uniform draws over a wide range.
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> wide(-6.0, 6.0);
  const int xs = 5, us = 3, os = results + 2;
  std::vector<double> X(static_cast<std::size_t>(points) * xs, 99.0), U(static_cast<std::size_t>(points) * us, 99.0);
  const double special[] = {0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-300, 1e300};
  for (int c = 0; c < points; ++c) {
    for (int j = 0; j < 2; ++j)
      X[static_cast<std::size_t>(c) * xs + j] = c < 8 ? special[(c + 3 * j) % 8] : wide(gen);
    U[static_cast<std::size_t>(c) * us] = c < 8 ? special[(c + 5) % 8] : wide(gen);
  }
  std::vector<double> out(static_cast<std::size_t>(points) * os, -7.0);
  std::vector<double> work(static_cast<std::size_t>(tape.registers()) * ExpressionTape::kBlock);
  tape.Eval(points, X.data(), xs, 2, U.data(), us, out.data(), os, work.data());

  int mismatches = 0;
  for (int c = 0; c < points; ++c) {
    vars[0] = X[static_cast<std::size_t>(c) * xs];
    vars[1] = X[static_cast<std::size_t>(c) * xs + 1];
    vars[2] = U[static_cast<std::size_t>(c) * us];
    int n = 0;
    const double* ref = p.Eval(n);
    for (int k = 0; k < n; ++k) {
      const double got = out[static_cast<std::size_t>(c) * os + k];
      const bool ok = tc.transcendental_blocks
                          ? (SameBits(got, ref[k]) || std::abs(got - ref[k]) <= 1e-14 * (1.0 + std::abs(ref[k])))
                          : SameBits(got, ref[k]);
      if (!ok && ++mismatches <= 3)
        ADD_FAILURE() << "point " << c << " (x = " << vars[0] << ", y = " << vars[1] << ", u = " << vars[2]
                      << ") result " << k << ": tape " << got << ", muparser " << ref[k];
    }
    // The entries between results are not written.
    for (int k = n; k < os; ++k) EXPECT_EQ(out[static_cast<std::size_t>(c) * os + k], -7.0);
  }
}

TEST(ExpressionTape, GivesTheInterpretersResultsForEveryKindOfOperation) {
  const std::vector<Case> cases = {
      {"x", false},
      {"3.5", false},
      {"x + y * u - x / y", false},
      {"2*x + 1", false},                        // folded to a x + b
      {"x^2 + y^3 - u^4 + x^2.5 + y^u", false},  // powers, optimised and general
      {"-x + (-y) * -u", false},                 // unary minus
      {"x < y", false}, {"x <= y", false}, {"x > y", false}, {"x >= y", false},
      {"x == y", false}, {"x != y", false}, {"x > 0 && y < 0", false}, {"x > 0 || u > 1", false},
      {"x > 0 ? y : u", false},
      {"x > 0 ? (y > 0 ? 1 : 2) : (u > 0 ? 3 : x*y)", false},   // nested conditionals
      {"x > 0 ? y > 0 ? 1 : 2 : 3", false},
      {"exp(x/3) + ln(abs(y) + 1) + log(abs(u) + 2) + sqrt(abs(x))", false},
      {"tanh(x) + abs(y) - abs(-u)", false},
      {"atan2(x, y) + tan(u) + asin(k) + acos(-k) + atan(x)", false},   // called through
      {"sinh(x/4) + cosh(y/4) + asinh(u) + log2(abs(x)+1) + log10(abs(y)+1)", false},
      {"sign(x) + rint(y) + min(x, y, u) + max(x, c) + sum(x, y, u, k) + avg(x, y)", false},
      {"k * x + c * u", false},                  // constants folded into the bytecode
      {"x, y, x*y + u", false},                  // several results
      {"sin(x) + cos(y) * u", true},
      {"x, -9.81 * sin(x) - 0.1 * y + u / 2", true},
      {"sin(x) > 0 ? cos(y) : sin(u)", true},
  };
  for (const Case& tc : cases) ExpectTapeMatchesInterpreter(tc, 300);  // more than two blocks
}

TEST(ExpressionTape, HandlesFewerCopiesThanOneBlockAndNone) {
  ExpectTapeMatchesInterpreter({"x*y - u", false}, 1);
  ExpectTapeMatchesInterpreter({"x*y - u", false}, ExpressionTape::kBlock);
  ExpectTapeMatchesInterpreter({"x*y - u", false}, ExpressionTape::kBlock + 1);
}

TEST(ExpressionTape, RecognisesMuparsersOwnFunctionsAsBlockKernels) {
  double vars[2] = {0.0, 0.0};
  mu::Parser p;
  p.DefineVar("x", &vars[0]);
  p.DefineVar("y", &vars[1]);
  p.SetExpr("sin(x) + cos(y) + exp(x) + sqrt(y) - x");
  p.Eval();
  const ExpressionTape tape = ExpressionTape::Compile(p, vars, 2);
  ASSERT_TRUE(tape.valid());
  EXPECT_EQ(tape.calls(), 0) << "muparser's sin/cos/exp/sqrt/unary minus should run as block kernels";
  p.SetExpr("atan2(x, y) + tan(x)");
  p.Eval();
  const ExpressionTape called = ExpressionTape::Compile(p, vars, 2);
  ASSERT_TRUE(called.valid());
  EXPECT_EQ(called.calls(), 2);
}

TEST(ExpressionTape, RefusesVariablesItWasNotGiven) {
  double vars[2] = {0.0, 0.0}, other = 1.0;
  mu::Parser p;
  p.DefineVar("x", &vars[0]);
  p.DefineVar("z", &other);
  p.SetExpr("x + z");
  p.Eval();
  EXPECT_FALSE(ExpressionTape::Compile(p, vars, 2).valid());
}

ExpressionModel PendulumModel() {
  ExpressionModel m;
  m.states = {"theta", "omega"};
  m.inputs = {"torque"};
  m.params = {{"g", 9.81}, {"l", 1.2}, {"m", 1.0}, {"b", 0.1}};
  m.f = {"omega", "g/l*sin(theta) - b/(m*l^2)*omega + torque/(m*l^2)"};
  return m;
}

TEST(ExpressionPlantBatch, RhsBatchEqualsRhsCopyByCopy) {
  const ExpressionPlant plant(PendulumModel(), "pend");
  ASSERT_TRUE(plant.has_batched_rhs());
  const int copies = 300, xs = 6, us = 2, ds = 4;  // strided as plant 2 of a stacked column
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> d(-3.0, 3.0);
  std::vector<double> X(copies * xs), U(copies * us), D(copies * ds, 0.0);
  for (double& v : X) v = d(gen);
  for (double& v : U) v = d(gen);
  plant.RhsBatch(copies, X.data() + 2, xs, U.data() + 1, us, D.data() + 1, ds);
  for (int c = 0; c < copies; ++c) {
    double ref[2];
    plant.Rhs(X.data() + c * xs + 2, U.data() + c * us + 1, ref);
    EXPECT_EQ(D[c * ds + 1], ref[0]) << c;
    EXPECT_NEAR(D[c * ds + 2], ref[1], 1e-14 * (1.0 + std::abs(ref[1]))) << c;
    EXPECT_EQ(D[c * ds], 0.0);
    EXPECT_EQ(D[c * ds + 3], 0.0);
  }
}

TEST(ExpressionPlantBatch, BuiltinPlantsKeepTheirRhsThroughTheDefaultBatch) {
  PendulumParams pp;
  pp.length = 0.9;
  const PendulumPlant plant(pp);
  const int copies = 7;
  std::vector<double> X(copies * 2), U(copies), D(copies * 2);
  for (int c = 0; c < copies; ++c) {
    X[c * 2] = 0.1 * c - 0.3;
    X[c * 2 + 1] = 0.05 * c;
    U[c] = 0.2 - 0.1 * c;
  }
  plant.RhsBatch(copies, X.data(), 2, U.data(), 1, D.data(), 2);
  for (int c = 0; c < copies; ++c) {
    double ref[2];
    plant.Rhs(X.data() + c * 2, U.data() + c, ref);
    EXPECT_EQ(D[c * 2], ref[0]);
    EXPECT_EQ(D[c * 2 + 1], ref[1]);
  }
}

}  // namespace
}  // namespace wcs::plants

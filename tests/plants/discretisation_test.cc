// plants::DiscretiseZoh (CVODE on the augmented system) against an independent reference: the
// exponential of the augmented block matrix [[Ac, Bc], [0, 0]] Ts computed by Eigen's
// MatrixFunctions (scaling and squaring with Pade approximants), and closed forms where they exist.

#include "wcs/plants/discretisation.h"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"

namespace wcs::plants {
namespace {

using wcs::testing::RelativeError;

// CVODE runs at rtol 1e-13 (DiscretisationIntegratorOptions) and the Pade exponential is accurate
// to a few ulps times the condition of the problem, so 1e-9 leaves four orders of margin while
// still failing for any modelling mistake (wrong block, wrong sign, wrong Ts).
constexpr double kRelTol = 1e-9;

struct ZohCase {
  std::string name;
  Matrix Ac;
  Matrix Bc;
  double Ts;
};

// [A B] from the top block rows of exp([[Ac, Bc], [0, 0]] Ts).
Discretisation ReferenceZoh(const Matrix& Ac, const Matrix& Bc, double Ts) {
  const Eigen::Index n = Ac.rows(), q = Bc.cols();
  Matrix M = Matrix::Zero(n + q, n + q);
  M.topLeftCorner(n, n) = Ac;
  M.topRightCorner(n, q) = Bc;
  const Matrix E = (M * Ts).exp();
  Discretisation d;
  d.A = E.topLeftCorner(n, n);
  d.B = E.topRightCorner(n, q);
  d.Ts = Ts;
  return d;
}

std::vector<ZohCase> Cases() {
  std::vector<ZohCase> cases;
  {
    // Singular Ac: the double integrator (both eigenvalues 0, Ac not invertible, so the
    // textbook formula B = Ac^{-1} (A - I) Bc cannot be used).
    Matrix Ac(2, 2), Bc(2, 1);
    Ac << 0, 1, 0, 0;
    Bc << 0, 1;
    cases.push_back({"DoubleIntegrator", Ac, Bc, 0.1});
    cases.push_back({"DoubleIntegratorLongPeriod", Ac, Bc, 2.0});
  }
  {
    // Complex eigenvalues: damped oscillator, -0.2 +- 1.99i.
    Matrix Ac(2, 2), Bc(2, 1);
    Ac << 0, 1, -4, -0.4;
    Bc << 0, 1;
    cases.push_back({"DampedOscillator", Ac, Bc, 0.1});
    cases.push_back({"DampedOscillatorLongPeriod", Ac, Bc, 1.5});
  }
  {
    // Three states, two inputs, coupled, with unstable modes.
    Matrix Ac(3, 3), Bc(3, 2);
    Ac << 0.5, 1.0, 0.0,
          0.0, -1.0, 2.0,
          1.0, 0.0, 0.3;
    Bc << 1.0, 0.0,
          0.0, 1.0,
          1.0, -0.5;
    cases.push_back({"ThreeStatesTwoInputsUnstable", Ac, Bc, 0.1});
    cases.push_back({"ThreeStatesTwoInputsUnstableLongPeriod", Ac, Bc, 1.0});
  }
  {
    // The paper's scalar plant, fastest one.
    cases.push_back({"PaperScalarAlpha2", Matrix::Constant(1, 1, 2.0), Matrix::Constant(1, 1, 1.0), 0.1});
  }
  return cases;
}

void PrintTo(const ZohCase& c, std::ostream* os) { *os << c.name << ", Ts = " << c.Ts; }

class ZohDiscretisationOfPlant : public ::testing::TestWithParam<ZohCase> {};

TEST_P(ZohDiscretisationOfPlant, MatchesExponentialOfAugmentedMatrix) {
  const ZohCase& c = GetParam();
  const Discretisation got = DiscretiseZoh(c.Ac, c.Bc, c.Ts, c.name);
  const Discretisation ref = ReferenceZoh(c.Ac, c.Bc, c.Ts);
  ASSERT_EQ(got.A.rows(), c.Ac.rows());
  ASSERT_EQ(got.A.cols(), c.Ac.cols());
  ASSERT_EQ(got.B.rows(), c.Bc.rows());
  ASSERT_EQ(got.B.cols(), c.Bc.cols());
  EXPECT_DOUBLE_EQ(got.Ts, c.Ts);
  const double err_a = RelativeError(got.A, ref.A);
  const double err_b = RelativeError(got.B, ref.B);
  EXPECT_LT(err_a, kRelTol) << "A =\n" << got.A << "\nexpected\n" << ref.A;
  EXPECT_LT(err_b, kRelTol) << "B =\n" << got.B << "\nexpected\n" << ref.B;
  std::printf("[ measure  ] %s: rel err A %.3e, B %.3e\n", c.name.c_str(), err_a, err_b);
}

INSTANTIATE_TEST_SUITE_P(Plants, ZohDiscretisationOfPlant, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<ZohCase>& param_info) { return param_info.param.name; });

TEST(ZohDiscretisation, TestCasesCoverTheIntendedSpectra) {
  // Guards the fixture itself: the cases must really be singular, complex and unstable.
  const std::vector<ZohCase> cases = Cases();
  EXPECT_DOUBLE_EQ(cases[0].Ac.determinant(), 0.0);
  const Eigen::VectorXcd osc = cases[2].Ac.eigenvalues();
  EXPECT_GT(std::abs(osc[0].imag()), 1.0);
  const Eigen::VectorXcd multi = cases[4].Ac.eigenvalues();
  EXPECT_GT(multi.real().maxCoeff(), 0.0);
  EXPECT_EQ(cases[4].Bc.cols(), 2);
}

TEST(ZohDiscretisation, DoubleIntegratorMatchesClosedForm) {
  // A = [[1, T], [0, 1]], B = [T^2 / 2, T].
  Matrix Ac(2, 2), Bc(2, 1);
  Ac << 0, 1, 0, 0;
  Bc << 0, 1;
  const double T = 0.3;
  const Discretisation d = DiscretiseZoh(Ac, Bc, T);
  Matrix A(2, 2), B(2, 1);
  A << 1, T, 0, 1;
  B << T * T / 2, T;
  EXPECT_LT(RelativeError(d.A, A), kRelTol) << d.A;
  EXPECT_LT(RelativeError(d.B, B), kRelTol) << d.B;
}

class ScalarZoh : public ::testing::TestWithParam<double> {};

TEST_P(ScalarZoh, MatchesPaperClosedForm) {
  // dx/dt = alpha x + beta u: A = e^{alpha Ts}, B = (e^{alpha Ts} - 1) / alpha * beta.
  const double alpha = GetParam(), beta = 1.7, Ts = 0.1;
  const Discretisation d =
      DiscretiseZoh(Matrix::Constant(1, 1, alpha), Matrix::Constant(1, 1, beta), Ts);
  const double a = std::exp(alpha * Ts);
  const double b = std::expm1(alpha * Ts) / alpha * beta;
  EXPECT_NEAR(d.A(0, 0), a, kRelTol * a);
  EXPECT_NEAR(d.B(0, 0), b, kRelTol * std::abs(b));
}

// alpha = linspace(0.5, 2.0, m) of the paper, a stable one and a strongly unstable one.
INSTANTIATE_TEST_SUITE_P(Alphas, ScalarZoh, ::testing::Values(0.5, 1.0, 1.5, 2.0, -3.0, 20.0));

TEST(ZohDiscretisation, RejectsNonPositiveSamplePeriod) {
  const Matrix Ac = Matrix::Constant(1, 1, 1.0), Bc = Matrix::Constant(1, 1, 1.0);
  EXPECT_THROW(DiscretiseZoh(Ac, Bc, 0.0), wcs::InputError);
  EXPECT_THROW(DiscretiseZoh(Ac, Bc, -0.1), wcs::InputError);
}

TEST(ZohDiscretisation, RejectsMismatchedShapes) {
  EXPECT_THROW(DiscretiseZoh(Matrix::Zero(2, 3), Matrix::Zero(2, 1), 0.1), wcs::InputError);
  EXPECT_THROW(DiscretiseZoh(Matrix::Zero(2, 2), Matrix::Zero(3, 1), 0.1), wcs::InputError);
}

}  // namespace
}  // namespace wcs::plants

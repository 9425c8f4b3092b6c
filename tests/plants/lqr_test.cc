// plants::SolveDiscreteLqr against the scalar closed form, a published coupled 2x2 closed form,
// a decoupled case and, for a genuinely coupled multi-input case, a second method: the stable
// invariant subspace of the symplectic matrix of the DARE.

#include "wcs/plants/lqr.h"

#include <cmath>
#include <complex>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"

namespace wcs::plants {
namespace {

using wcs::testing::RelativeError;

// The closed forms are evaluated in a cancellation-free way, so both sides are accurate to a few
// ulps times the conditioning of the DARE (<= 1e3 here); 1e-10 relative leaves a margin while a
// wrong root, a transposed gain or a missing term gives errors of order 1e-2 or more.
constexpr double kRelTol = 1e-10;

// ||A'PA - A'PB (R + B'PB)^{-1} B'PA + Q - P||_F / max(1, ||P||_F), typed independently.
double DareResidual(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R, const Matrix& P) {
  const Matrix S = R + B.transpose() * P * B;
  const Matrix F = B.transpose() * P * A;
  const Matrix rhs = A.transpose() * P * A - F.transpose() * S.inverse() * F + Q;
  return (rhs - P).norm() / std::max(1.0, P.norm());
}

// Scalar DARE x+ = a x + b u, weights q, r:  P = a^2 P - a^2 b^2 P^2 / (r + b^2 P) + q.
// Multiplying by (r + b^2 P):  b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0, whose roots have product
// -q r / b^2 <= 0, so the stabilising solution is the non-negative root
//   P = (-c + sqrt(c^2 + 4 b^2 q r)) / (2 b^2),  c = r - a^2 r - q b^2,
// written as 2 q r / (c + sqrt(c^2 + 4 b^2 q r)) when c > 0 to avoid cancellation.
// The gain is K = (r + b^2 P)^{-1} b P a.
struct ScalarLqr {
  double P, K;
};

ScalarLqr ScalarClosedForm(double a, double b, double q, double r) {
  const double c = r - a * a * r - q * b * b;
  const double disc = std::sqrt(c * c + 4.0 * b * b * q * r);
  const double P = c > 0 ? 2.0 * q * r / (c + disc) : (-c + disc) / (2.0 * b * b);
  return {P, a * b * P / (r + b * b * P)};
}

struct ScalarCase {
  std::string name;
  double a, b, q, r;
};

std::vector<ScalarCase> ScalarCases() {
  std::vector<ScalarCase> cases;
  // The paper's plants: dx/dt = alpha x + u, Ts = 0.1, alpha = linspace(0.5, 2.0, 15), Qc = 1, Rc = 0.1.
  for (int i = 0; i < 15; ++i) {
    const double alpha = 0.5 + 1.5 * i / 14.0;
    cases.push_back({"PaperAlpha" + std::to_string(i), std::exp(alpha * 0.1), std::expm1(alpha * 0.1) / alpha, 1.0, 0.1});
  }
  cases.push_back({"GoldenRatio", 1.0, 1.0, 1.0, 1.0});  // P^2 - P - 1 = 0, P = (1 + sqrt 5) / 2
  cases.push_back({"StableNegativePole", -0.6, 0.4, 2.0, 0.5});
  cases.push_back({"UnstableNegativeGain", 3.0, -2.0, 0.1, 10.0});
  cases.push_back({"StableZeroStateWeight", 0.5, 1.0, 0.0, 1.0});  // P = 0, K = 0
  cases.push_back({"VeryUnstable", std::exp(20.0), std::expm1(20.0) / 200.0, 1.0, 0.1});
  return cases;
}

void PrintTo(const ScalarCase& c, std::ostream* os) {
  *os << c.name << " (a " << c.a << ", b " << c.b << ", q " << c.q << ", r " << c.r << ")";
}

class ScalarDare : public ::testing::TestWithParam<ScalarCase> {};

TEST_P(ScalarDare, MatchesClosedForm) {
  const ScalarCase& c = GetParam();
  const Matrix A = Matrix::Constant(1, 1, c.a), B = Matrix::Constant(1, 1, c.b);
  const Matrix Q = Matrix::Constant(1, 1, c.q), R = Matrix::Constant(1, 1, c.r);
  const LqrSolution sol = SolveDiscreteLqr(A, B, Q, R, c.name);
  const ScalarLqr ref = ScalarClosedForm(c.a, c.b, c.q, c.r);
  EXPECT_NEAR(sol.P(0, 0), ref.P, kRelTol * std::max(1.0, std::abs(ref.P)));
  EXPECT_NEAR(sol.K(0, 0), ref.K, kRelTol * std::max(1.0, std::abs(ref.K)));
  EXPECT_NEAR(sol.closed_loop_spectral_radius, std::abs(c.a - c.b * ref.K), 1e-12 + 1e-9 * std::abs(c.a));
  EXPECT_LT(sol.closed_loop_spectral_radius, 1.0);
  std::printf("[ measure  ] %s: a=%.6g b=%.6g  P=%.12g (ref %.12g)  K=%.12g (ref %.12g)\n", c.name.c_str(), c.a,
              c.b, sol.P(0, 0), ref.P, sol.K(0, 0), ref.K);
}

INSTANTIATE_TEST_SUITE_P(Cases, ScalarDare, ::testing::ValuesIn(ScalarCases()),
                         [](const ::testing::TestParamInfo<ScalarCase>& param_info) { return param_info.param.name; });

TEST(DiscreteLqr, GoldenRatioCaseHasPublishedValue) {
  // a = b = q = r = 1: P = golden ratio, K = P / (1 + P) = 1 / golden ratio.
  const Matrix one = Matrix::Ones(1, 1);
  const LqrSolution sol = SolveDiscreteLqr(one, one, one, one);
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  EXPECT_NEAR(sol.P(0, 0), phi, 1e-13);
  EXPECT_NEAR(sol.K(0, 0), phi - 1.0, 1e-13);
}

TEST(DiscreteLqr, IdentitySystemDecouplesIntoScalarProblems) {
  // A = B = Q = R = I (2x2): P = phi I, K = (phi - 1) I.
  const Matrix I = Matrix::Identity(2, 2);
  const LqrSolution sol = SolveDiscreteLqr(I, I, I, I);
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  EXPECT_LT(RelativeError(sol.P, phi * I), kRelTol) << sol.P;
  EXPECT_LT(RelativeError(sol.K, (phi - 1.0) * I), kRelTol) << sol.K;
}

TEST(DiscreteLqr, DiscreteDoubleIntegratorMatchesPublishedClosedForm) {
  // R. Tedrake, Underactuated Robotics, ch. "Linear Quadratic Regulators", side note "Algebraic
  // solution": for A = [[1, 1], [0, 1]], B = [0, 1]', Q = I, R = 1 the DARE solution
  // S = [[a, b], [b, c]] satisfies b^2 = 1 + c, 1 + c + b c = a + a c, c^2 = 2 b + a + a c, with
  //   b = (1 + sqrt(21) + sqrt(2 (3 + sqrt(21)))) / 4,  hence c = b^2 - 1 and a = 1 + c / b.
  // K = (R + B'SB)^{-1} B'SA = [b, b + c] / (1 + c).
  Matrix A(2, 2), B(2, 1);
  A << 1, 1, 0, 1;
  B << 0, 1;
  const Matrix Q = Matrix::Identity(2, 2), R = Matrix::Identity(1, 1);
  const double b = (1.0 + std::sqrt(21.0) + std::sqrt(2.0 * (3.0 + std::sqrt(21.0)))) / 4.0;
  const double c = b * b - 1.0, a = 1.0 + c / b;
  ASSERT_NEAR(c * c, 2 * b + a + a * c, 1e-12);  // the third published equation holds
  Matrix P(2, 2), K(1, 2);
  P << a, b, b, c;
  K << b / (1 + c), (b + c) / (1 + c);
  const LqrSolution sol = SolveDiscreteLqr(A, B, Q, R);
  EXPECT_LT(RelativeError(sol.P, P), kRelTol) << sol.P << "\nexpected\n" << P;
  EXPECT_LT(RelativeError(sol.K, K), kRelTol) << sol.K << "\nexpected\n" << K;
  EXPECT_LT(DareResidual(A, B, Q, R, sol.P), 1e-13);
  std::printf("[ measure  ] double integrator: P = [%.10f %.10f; %.10f %.10f], K = [%.10f %.10f]\n", sol.P(0, 0),
              sol.P(0, 1), sol.P(1, 0), sol.P(1, 1), sol.K(0, 0), sol.K(0, 1));
}

// Second, independent method: with G = B R^{-1} B' and A invertible, the symplectic matrix
//   Z = [[A + G A^{-T} Q, -G A^{-T}], [-A^{-T} Q, A^{-T}]]
// has n eigenvalues inside the unit circle; their eigenvectors [U1; U2] span the stable invariant
// subspace and P = U2 U1^{-1}.
Matrix DareBySymplecticEigenvectors(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  const Eigen::Index n = A.rows();
  const Matrix G = B * R.inverse() * B.transpose();
  const Matrix AinvT = A.inverse().transpose();
  Matrix Z(2 * n, 2 * n);
  Z << A + G * AinvT * Q, -G * AinvT, -AinvT * Q, AinvT;
  Eigen::EigenSolver<Matrix> es(Z);
  Eigen::MatrixXcd U(2 * n, n);
  Eigen::Index k = 0;
  for (Eigen::Index j = 0; j < 2 * n; ++j) {
    if (std::abs(es.eigenvalues()[j]) < 1.0) {
      if (k < n) U.col(k) = es.eigenvectors().col(j);
      ++k;
    }
  }
  EXPECT_EQ(k, n) << "symplectic matrix should have exactly n stable eigenvalues";
  const Eigen::MatrixXcd Pc = U.bottomRows(n) * U.topRows(n).inverse();
  EXPECT_LT(Pc.imag().norm(), 1e-10 * Pc.real().norm());
  return Pc.real();
}

TEST(DiscreteLqr, CoupledMultiInputCaseMatchesSymplecticEigenvectorMethod) {
  Matrix A(3, 3), B(3, 2), Q(3, 3), R(2, 2);
  A << 1.1, 0.3, -0.2,
       0.0, 0.9, 0.5,
       0.4, -0.1, 1.3;
  B << 1.0, 0.0,
       0.2, 0.5,
       0.0, 1.0;
  Q << 2.0, 0.5, 0.0,
       0.5, 1.0, 0.3,
       0.0, 0.3, 1.5;
  R << 0.5, 0.1,
       0.1, 0.8;
  ASSERT_GT(A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);  // genuinely unstable
  const LqrSolution sol = SolveDiscreteLqr(A, B, Q, R);
  const Matrix P = DareBySymplecticEigenvectors(A, B, Q, R);
  const Matrix K = (R + B.transpose() * P * B).inverse() * B.transpose() * P * A;
  const double err_p = RelativeError(sol.P, P), err_k = RelativeError(sol.K, K);
  EXPECT_LT(err_p, kRelTol) << sol.P << "\nexpected\n" << P;
  EXPECT_LT(err_k, kRelTol) << sol.K << "\nexpected\n" << K;
  // Residual, symmetry and definiteness, computed here, not taken from the solver.
  const double residual = DareResidual(A, B, Q, R, sol.P);
  EXPECT_LT(residual, 1e-12);
  EXPECT_LT(sol.residual, 1e-12);
  EXPECT_LT((sol.P - sol.P.transpose()).norm(), 1e-12 * sol.P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(sol.P).eigenvalues().minCoeff(), 0.0);
  const double rho = (A - B * sol.K).eigenvalues().cwiseAbs().maxCoeff();
  EXPECT_LT(rho, 1.0);
  EXPECT_NEAR(sol.closed_loop_spectral_radius, rho, 1e-12);
  std::printf("[ measure  ] coupled 3x2: rel err P %.3e, K %.3e, DARE residual %.3e, rho %.6f\n", err_p, err_k,
              residual, rho);
}

TEST(DiscreteLqr, UnstabilisablePairThrowsInputError) {
  // Mode 1.5 is unstable and B has no component on it.
  Matrix A(2, 2), B(2, 1);
  A << 1.5, 0.0, 0.0, 0.5;
  B << 0.0, 1.0;
  EXPECT_THROW(SolveDiscreteLqr(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1), "unreachable"),
               wcs::InputError);
  // Zero input matrix, unstable scalar plant.
  EXPECT_THROW(SolveDiscreteLqr(Matrix::Constant(1, 1, 1.2), Matrix::Zero(1, 1), Matrix::Ones(1, 1),
                                Matrix::Ones(1, 1)),
               wcs::InputError);
}

TEST(DiscreteLqr, StabilisableWithUncontrollableStableModeSucceeds) {
  // The counterpart of the test above: the uncontrollable mode is stable, so the LQR exists.
  Matrix A(2, 2), B(2, 1);
  A << 0.5, 0.0, 0.0, 1.5;
  B << 0.0, 1.0;
  const LqrSolution sol = SolveDiscreteLqr(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1));
  // Decoupled: P = diag(1 / (1 - 0.25), scalar closed form of (1.5, 1, 1, 1)).
  const ScalarLqr s = ScalarClosedForm(1.5, 1.0, 1.0, 1.0);
  EXPECT_NEAR(sol.P(0, 0), 1.0 / 0.75, 1e-12);
  EXPECT_NEAR(sol.P(1, 1), s.P, 1e-12);
  EXPECT_NEAR(sol.P(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(sol.K(0, 1), s.K, 1e-12);
}

TEST(DiscreteLqr, NonPositiveDefiniteInputWeightThrowsInputError) {
  const Matrix A = Matrix::Constant(1, 1, 1.1), B = Matrix::Ones(1, 1), Q = Matrix::Ones(1, 1);
  EXPECT_THROW(SolveDiscreteLqr(A, B, Q, Matrix::Zero(1, 1)), wcs::InputError);
  EXPECT_THROW(SolveDiscreteLqr(A, B, Q, Matrix::Constant(1, 1, -0.1)), wcs::InputError);
  Matrix R(2, 2);
  R << 1.0, 2.0, 2.0, 1.0;  // symmetric, eigenvalues 3 and -1
  EXPECT_THROW(SolveDiscreteLqr(Matrix::Identity(2, 2), Matrix::Identity(2, 2), Matrix::Identity(2, 2), R),
               wcs::InputError);
}

TEST(DiscreteLqr, InvalidStateWeightOrShapesThrowInputError) {
  const Matrix I2 = Matrix::Identity(2, 2), R = Matrix::Ones(1, 1);
  Matrix B(2, 1);
  B << 0, 1;
  Matrix Qns(2, 2), Qneg(2, 2);
  Qns << 1, 0.5, 0, 1;          // not symmetric
  Qneg << 1, 0, 0, -1;          // indefinite
  EXPECT_THROW(SolveDiscreteLqr(I2, B, Qns, R), wcs::InputError);
  EXPECT_THROW(SolveDiscreteLqr(I2, B, Qneg, R), wcs::InputError);
  EXPECT_THROW(SolveDiscreteLqr(I2, B, Matrix::Identity(3, 3), R), wcs::InputError);
  EXPECT_THROW(SolveDiscreteLqr(I2, Matrix::Ones(3, 1), I2, R), wcs::InputError);
  EXPECT_THROW(SolveDiscreteLqr(I2, B, I2, Matrix::Identity(2, 2)), wcs::InputError);
}

TEST(DiscreteLqr, ErrorMessageNamesThePlant) {
  try {
    SolveDiscreteLqr(Matrix::Constant(1, 1, 2.0), Matrix::Zero(1, 1), Matrix::Ones(1, 1), Matrix::Ones(1, 1),
                     "boiler-3");
    FAIL() << "expected wcs::InputError";
  } catch (const wcs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("boiler-3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wcs::plants

// plants::CvodeBatchIntegrator (many plants as one ODE system) against the matrix exponential for
// linear plants and against plant-by-plant CvodeIntegrator runs at tight tolerance for pendulums.

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "common/check.h"
#include "plants/cvode_integrator.h"
#include "plants/plant.h"

namespace wcs::plants {
namespace {

IntegratorOptions Options(IntegratorOptions::Method method, double rtol) {
  IntegratorOptions o;
  o.method = method;
  o.rtol = rtol;
  o.atol = rtol * 1e-2;
  o.max_steps = 100000;
  return o;
}

class BatchMethods : public ::testing::TestWithParam<IntegratorOptions::Method> {};

// A scalar and a two-state linear plant, 7 columns, one interval: exact ZOH solution
// x(dt) = e^{A dt} x0 + (int_0^dt e^{A s} ds) B u from the augmented matrix exponential.
TEST_P(BatchMethods, LinearPlantsMatchTheMatrixExponential) {
  Matrix A1(1, 1), B1(1, 1), A2(2, 2), B2(2, 1);
  A1 << 1.5;
  B1 << 1.0;
  A2 << 0.0, 1.0, 2.0, -0.5;
  B2 << 0.0, 1.0;
  LinearPlant p1(A1, B1), p2(A2, B2);
  constexpr int kCols = 7;
  const double dt = 0.1;
  CvodeBatchIntegrator batch({&p1, &p2}, kCols, "test batch", Options(GetParam(), 1e-10));
  Matrix x(3, kCols), u(2, kCols);
  for (int c = 0; c < kCols; ++c) {
    x.col(c) << 0.3 * c - 1.0, 0.5 - 0.1 * c, 0.2 * c;
    u.col(c) << std::sin(c), std::cos(c);
  }
  const Matrix x0 = x;
  const std::vector<unsigned char> skip(kCols, 0);
  batch.Integrate(2.0, dt, u.data(), x.data(), skip.data(), kCols);
  auto zoh = [&](const Matrix& A, const Matrix& B, const Vector& xs, double us) {
    const int n = static_cast<int>(A.rows());
    Matrix aug = Matrix::Zero(n + 1, n + 1);
    aug.topLeftCorner(n, n) = A * dt;
    aug.topRightCorner(n, 1) = B * dt;
    const Matrix E = aug.exp();
    return Vector(E.topLeftCorner(n, n) * xs + E.topRightCorner(n, 1) * us);
  };
  for (int c = 0; c < kCols; ++c) {
    const Vector e1 = zoh(A1, B1, x0.col(c).head(1), u(0, c));
    const Vector e2 = zoh(A2, B2, x0.col(c).tail(2), u(1, c));
    EXPECT_NEAR(x(0, c), e1[0], 1e-8) << "column " << c;
    EXPECT_NEAR(x(1, c), e2[0], 1e-8) << "column " << c;
    EXPECT_NEAR(x(2, c), e2[1], 1e-8) << "column " << c;
  }
  EXPECT_GT(batch.stats().steps, 0);
}

// Pendulums of different lengths, many columns, some skipped: every integrated column agrees with
// its own CvodeIntegrator run (tight tolerances on both sides); skipped columns stay untouched.
TEST_P(BatchMethods, PendulumsAgreeWithPlantByPlantIntegrationAndSkipColumns) {
  std::vector<std::unique_ptr<PendulumPlant>> owned;
  std::vector<const Plant*> plants;
  for (int i = 0; i < 3; ++i) {
    PendulumParams pp;
    pp.length = 0.8 + 0.4 * i;
    owned.push_back(std::make_unique<PendulumPlant>(pp));
    plants.push_back(owned.back().get());
  }
  constexpr int kCols = 40, kColumns = 37;  // the last 3 columns are beyond `columns`
  CvodeBatchIntegrator batch(plants, kCols, "test batch", Options(GetParam(), 1e-10));
  Matrix x(6, kCols), u(3, kCols);
  std::vector<unsigned char> skip(kCols, 0);
  for (int c = 0; c < kCols; ++c) {
    for (int i = 0; i < 3; ++i) {
      x(2 * i, c) = 0.4 * std::sin(0.7 * c + i);
      x(2 * i + 1, c) = 0.3 * std::cos(1.3 * c - i);
      u(i, c) = 0.5 * std::sin(0.1 * c * (i + 1));
    }
    skip[c] = c % 5 == 3;
  }
  Matrix x_ref = x;
  for (int step = 0; step < 3; ++step) {
    const double t0 = 0.05 * step;
    batch.Integrate(t0, 0.05, u.data(), x.data(), skip.data(), kColumns);
    for (int c = 0; c < kColumns; ++c) {
      if (skip[c]) continue;
      for (int i = 0; i < 3; ++i) {
        CvodeIntegrator single(*plants[i], "single", Options(IntegratorOptions::Method::kBdf, 1e-11));
        single.Integrate(t0, 0.05, u.data() + Eigen::Index{c} * 3 + i, x_ref.data() + Eigen::Index{c} * 6 + 2 * i);
      }
    }
  }
  for (int c = 0; c < kCols; ++c) {
    if (skip[c] || c >= kColumns) {
      EXPECT_EQ(Vector(x.col(c)), Vector(x_ref.col(c))) << "column " << c << " must be left untouched";
      continue;
    }
    EXPECT_LT((x.col(c) - x_ref.col(c)).cwiseAbs().maxCoeff(), 1e-8) << "column " << c;
  }
}

TEST_P(BatchMethods, NonFiniteStateIsANumericalErrorAndLeavesTheBatchUnchanged) {
  PendulumPlant p(PendulumParams{});
  CvodeBatchIntegrator batch({&p}, 2, "test batch", Options(GetParam(), 1e-6));
  Matrix x(2, 2), u = Matrix::Zero(1, 2);
  x << 0.1, std::nan(""), 0.0, 0.0;
  const Matrix before = x;
  const std::vector<unsigned char> skip(2, 0);
  EXPECT_THROW(batch.Integrate(0.0, 0.05, u.data(), x.data(), skip.data(), 2), NumericalError);
  EXPECT_EQ(x.col(0), before.col(0));
}

INSTANTIATE_TEST_SUITE_P(Methods, BatchMethods,
                         ::testing::Values(IntegratorOptions::Method::kBdf, IntegratorOptions::Method::kAdams),
                         [](const auto& param_info) { return param_info.param == IntegratorOptions::Method::kBdf ? "Bdf" : "Adams"; });

}  // namespace
}  // namespace wcs::plants

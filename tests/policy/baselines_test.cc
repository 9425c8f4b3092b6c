#include "wcs/policy/baselines.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::policy {
namespace {

using Eigen::Index;

// Uniform on (-1, 1), from an explicit test stream.
Matrix RandomMatrix(Index rows, Index cols, std::uint64_t tag) {
  random::RandomStream rng(31, random::Purpose::kTest, tag, 0);
  Matrix out(rows, cols);
  for (Index j = 0; j < cols; ++j) {
    for (Index i = 0; i < rows; ++i) out(i, j) = 2.0 * rng.Uniform() - 1.0;
  }
  return out;
}

// m scalar plants dx = ... with x* = x_op[i] and Q = 1.
SystemLayout ScalarLayout(int m, double p_max, double x_op = 0.0) {
  SystemLayout layout;
  for (int i = 0; i < m; ++i) {
    layout.plants.push_back(
        {"p" + std::to_string(i), i, 1, Vector::Constant(1, x_op), Matrix::Identity(1, 1)});
  }
  layout.state_dim = m;
  layout.p_max = p_max;
  return layout;
}

// One scalar plant (Q = 1) and one 2-state plant with a non-diagonal Q.
SystemLayout MixedLayout(double p_max) {
  SystemLayout layout;
  Matrix q2(2, 2);
  q2 << 2.0, 0.5, 0.5, 1.0;
  Vector op2(2);
  op2 << 1.0, -1.0;
  layout.plants = {{"scalar", 0, 1, Vector::Zero(1), Matrix::Identity(1, 1)}, {"vector", 1, 2, op2, q2}};
  layout.state_dim = 3;
  layout.p_max = p_max;
  return layout;
}

TEST(EqualPolicy, GivesEveryPlantPmaxOverM) {
  const SystemLayout layout = ScalarLayout(4, 6.0);
  const EqualPolicy policy(layout);
  EXPECT_EQ(policy.name(), "equal");
  const Matrix x = RandomMatrix(4, 5, 1), h = RandomMatrix(4, 5, 2).cwiseAbs();
  Matrix p(4, 5);
  policy.Allocate(x, h, p);
  EXPECT_EQ(p, Matrix::Constant(4, 5, 1.5));
}

TEST(ControlAwarePolicy, IsProportionalToTheDistanceFromEquilibriumForScalarPlants) {
  const SystemLayout layout = ScalarLayout(3, 6.0, 0.5);
  const ControlAwarePolicy policy(layout);
  EXPECT_EQ(policy.name(), "control-aware");
  Matrix x(3, 2);
  x << 1.5, 0.5,  //
      -0.5, 0.7,  //
      0.0, -1.5;
  const Matrix h = Matrix::Ones(3, 2);
  Matrix p(3, 2);
  policy.Allocate(x, h, p);
  for (Index n = 0; n < 2; ++n) {
    const Vector d = (x.col(n).array() - 0.5).abs();
    EXPECT_NEAR(p.col(n).sum(), 6.0, 1e-12 * 6.0);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(p(i, n), 6.0 * d[i] / d.sum(), 1e-12) << i << ", " << n;
  }
  EXPECT_EQ(p(1, 0) / p(0, 0), 1.0);  // |-0.5 - 0.5| = |1.5 - 0.5|
  EXPECT_EQ(p(0, 1), 0.0);            // at equilibrium
}

TEST(ControlAwarePolicy, UsesTheQNormForAVectorPlant) {
  const SystemLayout layout = MixedLayout(3.0);
  const ControlAwarePolicy policy(layout);
  Matrix x(3, 3);
  x << -2.0, 0.1, 1.0,  //
      2.0, 1.0, 0.0,    //
      0.5, -3.0, 1.0;
  const Matrix h = Matrix::Ones(2, 3);
  Matrix p(2, 3);
  policy.Allocate(x, h, p);
  const Matrix& Q = layout.plants[1].Q;
  for (Index n = 0; n < 3; ++n) {
    const Vector e = x.col(n).tail(2) - layout.plants[1].x_op;
    const double d2 = std::sqrt(e.dot(Q * e));
    const double d1 = std::abs(x(0, n));
    EXPECT_NEAR(p.col(n).sum(), 3.0, 1e-12 * 3.0);
    EXPECT_NEAR(p(0, n), 3.0 * d1 / (d1 + d2), 1e-12) << "column " << n;
    EXPECT_NEAR(p(1, n), 3.0 * d2 / (d1 + d2), 1e-12) << "column " << n;
  }
}

TEST(ControlAwarePolicy, SplitsEquallyWhenAllObservedStatesAreAtEquilibrium) {
  const SystemLayout layout = MixedLayout(4.0);
  const ControlAwarePolicy policy(layout);
  Matrix x(3, 2);
  x << 0.0, 0.0,  //
      1.0, 1.0,   //
      -1.0, -1.0;
  Matrix p(2, 2);
  policy.Allocate(x, Matrix::Ones(2, 2), p);
  EXPECT_EQ(p, Matrix::Constant(2, 2, 2.0));
}

TEST(ControlAwarePolicy, SumsToPmaxOverARandomBatch) {
  const SystemLayout layout = ScalarLayout(15, 6.0);
  const ControlAwarePolicy policy(layout);
  const Matrix x = 3.0 * RandomMatrix(15, 200, 3);
  Matrix p(15, 200);
  policy.Allocate(x, Matrix::Ones(15, 200), p);
  for (Index n = 0; n < 200; ++n) {
    EXPECT_NEAR(p.col(n).sum(), 6.0, 1e-12 * 6.0);
    EXPECT_GE(p.col(n).minCoeff(), 0.0);
  }
}

}  // namespace
}  // namespace wcs::policy

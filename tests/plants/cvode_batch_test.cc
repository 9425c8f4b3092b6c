// plants::CvodeBatchIntegrator (many plants as one ODE system) against the matrix exponential for
// linear plants and against plant-by-plant CvodeIntegrator runs at tight tolerance for pendulums.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "wcs/common/check.h"
#include "wcs/plants/cvode_integrator.h"
#include "wcs/plants/plant.h"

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

// A pendulum whose Rhs differs from PendulumPlant's: the batch must not take its built-in
// pendulum kernel for it.
class TorsionPendulum : public PendulumPlant {
 public:
  using PendulumPlant::PendulumPlant;
  void Rhs(const double* x, const double* u, double* dx) const override {
    PendulumPlant::Rhs(x, u, dx);
    dx[1] -= 4.0 * x[0];
  }
  bool has_jacobian() const override { return false; }
};

// Pendulums (the batch's vectorised kernel), a linear plant and a pendulum subclass (both through
// their own Rhs) in one batch with skipped columns: every column agrees with plant-by-plant runs.
TEST_P(BatchMethods, MixedPlantKindsAgreeWithPlantByPlantIntegration) {
  PendulumParams pp;
  pp.length = 1.3;
  PendulumPlant pend(pp);
  TorsionPendulum torsion(pp);
  Matrix A(2, 2), B(2, 1);
  A << 0.0, 1.0, -2.0, -0.3;
  B << 0.0, 1.0;
  LinearPlant lin(A, B);
  const std::vector<const Plant*> plants = {&pend, &lin, &torsion, &pend};
  constexpr int kCols = 13;
  CvodeBatchIntegrator batch(plants, kCols, "test batch", Options(GetParam(), 1e-10));
  Matrix x(8, kCols), u(4, kCols);
  std::vector<unsigned char> skip(kCols, 0);
  for (int c = 0; c < kCols; ++c) {
    for (int j = 0; j < 8; ++j) x(j, c) = 0.6 * std::sin(0.9 * c + 1.7 * j);
    for (int i = 0; i < 4; ++i) u(i, c) = std::cos(0.4 * c + i);
    skip[c] = c % 4 == 1;
  }
  Matrix x_ref = x;
  for (int step = 0; step < 2; ++step) {
    const double t0 = 0.05 * step;
    batch.Integrate(t0, 0.05, u.data(), x.data(), skip.data(), kCols);
    for (int c = 0; c < kCols; ++c) {
      if (skip[c]) continue;
      for (int i = 0; i < 4; ++i) {
        CvodeIntegrator single(*plants[i], "single", Options(IntegratorOptions::Method::kBdf, 1e-11));
        single.Integrate(t0, 0.05, u.data() + Eigen::Index{c} * 4 + i, x_ref.data() + Eigen::Index{c} * 8 + 2 * i);
      }
    }
  }
  for (int c = 0; c < kCols; ++c) {
    if (skip[c]) {
      EXPECT_EQ(Vector(x.col(c)), Vector(x_ref.col(c))) << "column " << c << " must be left untouched";
      continue;
    }
    EXPECT_LT((x.col(c) - x_ref.col(c)).cwiseAbs().maxCoeff(), 1e-8) << "column " << c;
  }
}

// The batched path at the pendulum scenario's tolerances (rtol 1e-6, atol 1e-8) over ten sample
// intervals with inputs changing at every instant, against a tight-tolerance reference per plant:
// no plant may end up less accurate than when the same plant is integrated on its own at the same
// tolerances (the per-plant fallback path). Errors are in units of the plant's own tolerance
// rtol |x| + atol at the final state.
TEST_P(BatchMethods, EveryPlantIsAtLeastAsAccurateAsOnItsOwn) {
  constexpr int kPlants = 4, kCols = 50, kIntervals = 10;
  std::vector<std::unique_ptr<PendulumPlant>> owned;
  std::vector<const Plant*> plants;
  for (int i = 0; i < kPlants; ++i) {
    PendulumParams pp;
    pp.length = 0.8 + 0.8 * i / (kPlants - 1);
    owned.push_back(std::make_unique<PendulumPlant>(pp));
    plants.push_back(owned.back().get());
  }
  const IntegratorOptions loose = Options(GetParam(), 1e-6);
  CvodeBatchIntegrator batch(plants, kCols, "test batch", loose);
  Matrix x(2 * kPlants, kCols), u(kPlants, kCols);
  for (int c = 0; c < kCols; ++c)
    for (int i = 0; i < kPlants; ++i) {
      x(2 * i, c) = 0.3 * std::sin(0.37 * c + 1.1 * i);
      x(2 * i + 1, c) = 0.5 * std::cos(0.91 * c - 0.7 * i);
    }
  Matrix x_alone = x, x_ref = x;
  const std::vector<unsigned char> skip(kCols, 0);
  std::vector<CvodeIntegrator> alone, ref;
  for (int i = 0; i < kPlants; ++i) {
    alone.emplace_back(*plants[i], "alone", loose);
    ref.emplace_back(*plants[i], "reference", Options(IntegratorOptions::Method::kBdf, 1e-12));
  }
  batch.ForgetHistory();
  for (int k = 0; k < kIntervals; ++k) {
    const double t0 = 0.05 * k;
    for (int c = 0; c < kCols; ++c)
      for (int i = 0; i < kPlants; ++i) u(i, c) = 2.0 * std::sin(0.3 * c + 0.9 * i + 1.7 * k);
    batch.Integrate(t0, 0.05, u.data(), x.data(), skip.data(), kCols);
    for (int c = 0; c < kCols; ++c)
      for (int i = 0; i < kPlants; ++i) {
        const double* uc = u.data() + Eigen::Index{c} * kPlants + i;
        alone[i].Integrate(t0, 0.05, uc, x_alone.data() + Eigen::Index{c} * 2 * kPlants + 2 * i);
        ref[i].Integrate(t0, 0.05, uc, x_ref.data() + Eigen::Index{c} * 2 * kPlants + 2 * i);
      }
  }
  double worst_batch = 0, worst_alone = 0, worst_ratio = 0, sum_batch = 0, sum_alone = 0;
  for (int c = 0; c < kCols; ++c)
    for (int i = 0; i < kPlants; ++i) {
      double eb = 0, ea = 0;  // the plant's error in units of its tolerance (max over its states)
      for (int j = 2 * i; j < 2 * i + 2; ++j) {
        const double tol = loose.rtol * std::abs(x_ref(j, c)) + loose.atol;
        eb = std::max(eb, std::abs(x(j, c) - x_ref(j, c)) / tol);
        ea = std::max(ea, std::abs(x_alone(j, c) - x_ref(j, c)) / tol);
      }
      worst_batch = std::max(worst_batch, eb);
      sum_batch += eb;
      sum_alone += ea;
      worst_alone = std::max(worst_alone, ea);
      worst_ratio = std::max(worst_ratio, eb / std::max(ea, 1e-3));
      EXPECT_LE(eb, std::max(ea, 1e-3)) << "plant " << i << ", column " << c;
    }
  std::printf("[ measure  ] batch vs alone after %d intervals, in tolerances: worst %.3g vs %.3g, mean %.3g vs %.3g, "
              "worst ratio %.3g\n", kIntervals, worst_batch, worst_alone, sum_batch / (kPlants * kCols),
              sum_alone / (kPlants * kCols), worst_ratio);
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

#include "wcs/policy/deep_set.h"

#include <gtest/gtest.h>

#include <cmath>

#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "wcs/policy/learned_policy.h"
#include "policy_fixtures.h"

namespace wcs::policy {
namespace {

LearnedPolicyConfig DeepSetConfig(InputFeatures features, bool unused) {
  LearnedPolicyConfig cfg;
  cfg.architecture = Architecture::kDeepSet;
  cfg.features = features;
  cfg.hidden = {6, 5};
  cfg.unused_power_logit = unused;
  return cfg;
}

struct Case {
  InputFeatures features;
  int dim;
  bool unused;
};

class DeepSetGradient : public ::testing::TestWithParam<Case> {};

// L = sum(W .* mu) has dL/dmu = W; BackwardLogits must give dL/dtheta of phi, rho and omega,
// checked against central differences of L in every parameter.
TEST_P(DeepSetGradient, BackwardMatchesFiniteDifferences) {
  const Case c = GetParam();
  const int m = 4, N = 7;
  LearnedPolicy pol(PlantLayout(m, c.dim, 3.0), DeepSetConfig(c.features, c.unused));
  pol.Initialize(11);
  const Vector theta = pol.params() + 0.3 * TestNormals(static_cast<int>(pol.num_params()), 1, 5, 1.0);
  pol.set_params(theta);
  const Matrix X = TestNormals(m * c.dim, N, 1, 2.0), H = TestNormals(m, N, 2, 1.0).cwiseAbs();
  pol.FitNormalisation(X, H);
  const Matrix W = TestNormals(pol.k(), N, 3, 1.0);
  LearnedPolicyWorkspace ws;
  pol.Logits(X, H, &ws);
  Vector grad = Vector::Zero(pol.num_params());
  pol.BackwardLogits(W, &ws, grad);
  const double worst = WorstLogitsGradientError(pol, theta, X, H, W, grad);
  // Central differences of a piecewise-linear network: error O(h^2) away from ReLU kinks.
  EXPECT_LT(worst, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Variants, DeepSetGradient,
                         ::testing::Values(Case{InputFeatures::kScaleInvariant, 1, false},
                                           Case{InputFeatures::kScaleInvariant, 1, true},
                                           Case{InputFeatures::kRaw, 2, true},
                                           Case{InputFeatures::kScaleInvariant, 2, false}));

TEST(DeepSet, ParameterCountDoesNotDependOnTheNumberOfPlants) {
  const LearnedPolicy a(PlantLayout(3, 1, 0.9), DeepSetConfig(InputFeatures::kScaleInvariant, true));
  const LearnedPolicy b(PlantLayout(300, 1, 90.0), DeepSetConfig(InputFeatures::kScaleInvariant, true));
  EXPECT_EQ(a.num_params(), b.num_params());
  EXPECT_EQ(a.feature_dim(), b.feature_dim());
  // phi: 3 -> 6 -> 5 -> 5, rho: 3 + 5 -> 6 -> 5 -> 1, omega: 5 -> 1.
  EXPECT_EQ(a.num_params(), (6 * 4 + 5 * 7 + 5 * 6) + (6 * 9 + 5 * 7 + 1 * 6) + 6);
  EXPECT_EQ(DeepSetNetwork::NumParams(3, {6, 5}, true), a.num_params());
}

// Permuting the plants permutes the per-plant logits and leaves the unused-power logit alone.
TEST(DeepSet, PermutingThePlantsPermutesTheLogits) {
  const int m = 5, N = 3;
  LearnedPolicy pol(PlantLayout(m, 1, 1.5), DeepSetConfig(InputFeatures::kScaleInvariant, true));
  pol.Initialize(3);
  pol.set_params(pol.params() + 0.3 * TestNormals(static_cast<int>(pol.num_params()), 1, 8, 1.0));
  const Matrix X = TestNormals(m, N, 1, 2.0), H = TestNormals(m, N, 2, 1.0).cwiseAbs();
  pol.FitNormalisation(X, H);
  const int perm[m] = {3, 0, 4, 1, 2};
  Matrix Xp(m, N), Hp(m, N);
  for (int i = 0; i < m; ++i) {
    Xp.row(i) = X.row(perm[i]);
    Hp.row(i) = H.row(perm[i]);
  }
  LearnedPolicyWorkspace ws;
  const Matrix mu = pol.Logits(X, H, &ws);
  const Matrix mup = pol.Logits(Xp, Hp, &ws);
  for (int e = 0; e < N; ++e) {
    for (int i = 0; i < m; ++i) EXPECT_NEAR(mup(i, e), mu(perm[i], e), 1e-12);
    EXPECT_NEAR(mup(m, e), mu(m, e), 1e-12);
  }
}

// Closed form of the transfer: a system of 2m plants holding every plant of an m-plant system
// twice, with twice the budget, has the same RMS state and the same mean pool, so each copy gets
// the same logit as its original and the same power, and the unused share is the same (the
// log m offset of the unused logit).
TEST(DeepSet, DuplicatingEveryPlantKeepsEachPlantsPower) {
  const int m = 4, N = 5;
  const LearnedPolicyConfig cfg = DeepSetConfig(InputFeatures::kScaleInvariant, true);
  LearnedPolicy small(PlantLayout(m, 1, 1.2), cfg), big(PlantLayout(2 * m, 1, 2.4), cfg);
  small.Initialize(9);
  const Vector theta = small.params() + 0.3 * TestNormals(static_cast<int>(small.num_params()), 1, 4, 1.0);
  small.set_params(theta);
  big.set_params(theta);
  const Matrix X = TestNormals(m, N, 1, 2.0), H = TestNormals(m, N, 2, 1.0).cwiseAbs();
  small.FitNormalisation(X, H);
  big.set_normalisation(small.normalisation_offset(), small.normalisation_scale());
  Matrix X2(2 * m, N), H2(2 * m, N);
  X2 << X, X;
  H2 << H, H;
  Matrix p(m, N), p2(2 * m, N);
  small.Allocate(Observation(X, H), p);
  big.Allocate(Observation(X2, H2), p2);
  for (int e = 0; e < N; ++e)
    for (int i = 0; i < m; ++i) {
      EXPECT_NEAR(p2(i, e), p(i, e), 1e-12);
      EXPECT_NEAR(p2(m + i, e), p(i, e), 1e-12);
    }
  // Some power is left unused, the same share at both sizes.
  EXPECT_LT(p.colwise().sum().maxCoeff(), 1.2);
  EXPECT_NEAR((p2.colwise().sum() / 2.4 - p.colwise().sum() / 1.2).cwiseAbs().maxCoeff(), 0.0, 1e-12);
}

TEST(DeepSet, LogitsOfABatchEqualThoseOfItsColumnsOneByOne) {
  const int m = 6, N = 9;
  LearnedPolicy pol(PlantLayout(m, 1, 1.8), DeepSetConfig(InputFeatures::kScaleInvariant, false));
  pol.Initialize(2);
  const Matrix X = TestNormals(m, N, 1, 2.0), H = TestNormals(m, N, 2, 1.0).cwiseAbs();
  pol.FitNormalisation(X, H);
  LearnedPolicyWorkspace ws, one;
  const Matrix mu = pol.Logits(X, H, &ws);
  for (int e = 0; e < N; ++e) {
    const Matrix col = pol.Logits(X.col(e), H.col(e), &one);
    EXPECT_NEAR((col - mu.col(e)).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  }
}

TEST(DeepSet, RejectsPlantsOfDifferentStateDimensions) {
  SystemLayout l = PlantLayout(2, 1, 1.0);
  PlantSlot s = l.plants[0];
  s.offset = 2;
  s.dim = 2;
  s.x_op = Vector::Zero(2);
  s.Q = Matrix::Identity(2, 2);
  l.plants.push_back(s);
  l.state_dim = 4;
  EXPECT_THROW(LearnedPolicy(l, DeepSetConfig(InputFeatures::kScaleInvariant, false)), InputError);
}

}  // namespace
}  // namespace wcs::policy

// The deep-set policy with the interference graph (policy.graph: interference; DeepSetNetwork's
// graph pool n_i = sum_j W_ij phi_j, W = G / mean row sum): its gradient against central
// differences; permuting the plants together with G's rows and columns permutes the logits;
// each plant's pool is the gain-weighted sum of its interferers' embeddings, recomputed in the
// test; and the option's refusals.

#include <gtest/gtest.h>

#include <cmath>

#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "wcs/policy/deep_set.h"
#include "wcs/policy/learned_policy.h"
#include "policy_fixtures.h"

namespace wcs::policy {
namespace {

SystemLayout Layout(int m, const Matrix& G) {
  SystemLayout l = PlantLayout(m, 1, 2.0);
  l.interference = G;
  return l;
}

Matrix Gains(int m, std::uint64_t seed) {
  Matrix G = TestNormals(m, m, seed, 1.0).cwiseAbs();
  G.diagonal().setZero();
  return G;
}

LearnedPolicyConfig GraphConfig(bool unused) {
  LearnedPolicyConfig c;
  c.architecture = Architecture::kDeepSet;
  c.hidden = {6, 5};
  c.unused_power_logit = unused;
  c.interference_graph = true;
  return c;
}

class GraphPoolGradient : public ::testing::TestWithParam<bool> {};

TEST_P(GraphPoolGradient, BackwardMatchesFiniteDifferences) {
  const int m = 4, N = 6;
  LearnedPolicy pol(Layout(m, Gains(m, 9)), GraphConfig(GetParam()));
  pol.Initialize(11);
  const Vector theta = pol.params() + 0.3 * TestNormals(static_cast<int>(pol.num_params()), 1, 5, 1.0);
  pol.set_params(theta);
  const Matrix X = TestNormals(m, N, 1, 2.0), H = TestNormals(m, N, 2, 1.0).cwiseAbs();
  pol.FitNormalisation(X, H);
  const Matrix W = TestNormals(pol.k(), N, 3, 1.0);
  LearnedPolicyWorkspace ws;
  pol.Logits(X, H, &ws);
  Vector grad = Vector::Zero(pol.num_params());
  pol.BackwardLogits(W, &ws, grad);
  const double worst = WorstLogitsGradientError(pol, theta, X, H, W, grad);
  EXPECT_LT(worst, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(UnusedPowerLogit, GraphPoolGradient, ::testing::Values(false, true));

TEST(GraphPool, AddsOnePooledBlockToRhosInputAndNothingElse) {
  const int m = 5;
  const LearnedPolicy with(Layout(m, Gains(m, 1)), GraphConfig(true));
  LearnedPolicyConfig plain = GraphConfig(true);
  plain.interference_graph = false;
  const LearnedPolicy without(Layout(m, Gains(m, 1)), plain);
  // rho's first layer takes 5 more inputs (P = 5), 6 units: 30 more weights.
  EXPECT_EQ(with.num_params() - without.num_params(), 6 * 5);
  EXPECT_EQ(DeepSetNetwork::NumParams(3, {6, 5}, true, true), with.num_params());
}

TEST(GraphPool, PermutingThePlantsWithTheirGainsPermutesTheLogits) {
  const int m = 5, N = 3;
  const Matrix G = Gains(m, 4);
  const int perm[m] = {3, 0, 4, 1, 2};
  Matrix Gp(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) Gp(i, j) = G(perm[i], perm[j]);
  LearnedPolicy a(Layout(m, G), GraphConfig(true)), b(Layout(m, Gp), GraphConfig(true));
  a.Initialize(3);
  a.set_params(a.params() + 0.3 * TestNormals(static_cast<int>(a.num_params()), 1, 8, 1.0));
  b.set_params(a.params());
  const Matrix X = TestNormals(m, N, 1, 2.0), H = TestNormals(m, N, 2, 1.0).cwiseAbs();
  a.FitNormalisation(X, H);
  b.set_normalisation(a.normalisation_offset(), a.normalisation_scale());
  Matrix Xp(m, N), Hp(m, N);
  for (int i = 0; i < m; ++i) {
    Xp.row(i) = X.row(perm[i]);
    Hp.row(i) = H.row(perm[i]);
  }
  LearnedPolicyWorkspace ws;
  const Matrix mu = a.Logits(X, H, &ws);
  const Matrix mup = b.Logits(Xp, Hp, &ws);
  for (int e = 0; e < N; ++e) {
    for (int i = 0; i < m; ++i) EXPECT_NEAR(mup(i, e), mu(perm[i], e), 1e-12);
    EXPECT_NEAR(mup(m, e), mu(m, e), 1e-12);
  }
  // The graph matters: the same policy on another graph gives other logits.
  LearnedPolicy c(Layout(m, Gains(m, 5)), GraphConfig(true));
  c.set_params(a.params());
  c.set_normalisation(a.normalisation_offset(), a.normalisation_scale());
  EXPECT_GT((c.Logits(X, H, &ws).topRows(m) - mu.topRows(m)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(GraphPool, EachPlantsPoolIsTheGainWeightedSumOfItsInterferersEmbeddings) {
  // rho's input for plant i holds n_i = sum_j W_ij phi_j with W = G / (mean row sum of G),
  // recomputed here from phi on the normalised features; plant 0 hears plant 1 only.
  const int m = 3, N = 2, P = 5;
  Matrix G(3, 3);
  G << 0, 1, 0,
       1, 0, 2,
       1, 1, 0;
  LearnedPolicy pol(Layout(m, G), GraphConfig(false));
  pol.Initialize(2);
  pol.set_params(pol.params() + 0.5 * TestNormals(static_cast<int>(pol.num_params()), 1, 3, 1.0));
  const Matrix X = TestNormals(m, 8, 1, 2.0), H = TestNormals(m, 8, 2, 1.0).cwiseAbs();
  pol.FitNormalisation(X, H);
  LearnedPolicyWorkspace ws;
  pol.Logits(X.leftCols(N), H.leftCols(N), &ws);
  const int F = pol.feature_dim();
  const Matrix rho_in = ws.deep_set.rho_in;
  ASSERT_EQ(rho_in.rows(), F + 2 * P);
  MlpWorkspace mws;
  const Matrix phi = pol.deep_set()->phi().Forward(rho_in.topRows(F), &mws);  // P x (N m)
  const double scale = G.sum() / m;
  for (int e = 0; e < N; ++e)
    for (int i = 0; i < m; ++i) {
      Vector want = Vector::Zero(P);
      for (int j = 0; j < m; ++j) want += G(i, j) / scale * phi.col(e * m + j);
      EXPECT_LT((rho_in.block(F + P, e * m + i, P, 1) - want).cwiseAbs().maxCoeff(), 1e-12) << "plant " << i;
    }
}

TEST(GraphPool, IsRefusedWithoutInterferenceAndOutsideTheDeepSet) {
  EXPECT_THROW(LearnedPolicy(Layout(3, Matrix()), GraphConfig(false)), InputError);
  EXPECT_THROW(LearnedPolicy(Layout(3, Matrix::Zero(3, 3)), GraphConfig(false)), InputError);
  LearnedPolicyConfig c = GraphConfig(false);
  c.architecture = Architecture::kCentral;
  EXPECT_THROW(LearnedPolicy(Layout(3, Gains(3, 1)), c), InputError);
}

}  // namespace
}  // namespace wcs::policy

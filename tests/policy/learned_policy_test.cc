#include "wcs/policy/learned_policy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "policy_fixtures.h"

namespace wcs::policy {
namespace {

struct Case {
  Architecture architecture;
  InputFeatures features;
  int dim;
  bool unused;
  bool time = false;  ///< policy.time_input (horizon 12): H gains a row of the time to go
};

class LearnedPolicyGradient : public ::testing::TestWithParam<Case> {};

// The loss L = sum(W .* mu) has dL/dmu = W; BackwardLogits must give dL/dtheta, checked against
// central differences of L in every parameter (network weights and plant embeddings).
TEST_P(LearnedPolicyGradient, BackwardMatchesFiniteDifferences) {
  const Case c = GetParam();
  const int m = 4, N = 7;
  LearnedPolicyConfig cfg;
  cfg.architecture = c.architecture;
  cfg.features = c.features;
  cfg.hidden = {6, 5};
  cfg.embedding_dim = 3;
  cfg.unused_power_logit = c.unused;
  cfg.time_input = c.time;
  cfg.time_horizon = c.time ? 12 : 0;
  LearnedPolicy pol(PlantLayout(m, c.dim), cfg);
  pol.Initialize(11);
  // Larger last layer than the default 0.01 so every parameter matters at this tolerance.
  Vector theta = pol.params() + 0.3 * TestNormals(static_cast<int>(pol.num_params()), 1, 5, 1.0);
  pol.set_params(theta);
  const Matrix X = TestNormals(m * c.dim, N, 1, 2.0);
  Matrix H = TestNormals(m + (c.time ? 1 : 0), N, 2, 1.0).cwiseAbs();
  if (c.time)
    for (int e = 0; e < N; ++e) H(m, e) = (12.0 - e) / 12.0;  // steps 0..N-1
  pol.FitNormalisation(X, H);
  const Matrix W = TestNormals(pol.k(), N, 3, 1.0);
  LearnedPolicyWorkspace ws;
  pol.Logits(X, H, &ws);
  Vector grad = Vector::Zero(pol.num_params());
  pol.BackwardLogits(W, &ws, grad);
  {
    // The rollout's path: Logits writing the network's activations into a store, and the gradient
    // backpropagated from views of it, give the same logits and gradient to the bit.
    const std::vector<int>& sizes = pol.network().layer_sizes();
    const Eigen::Index cols = c.architecture == Architecture::kCentral ? N : Eigen::Index{N} * m;
    std::vector<Matrix> store;
    Mlp::ActivationSink sink;
    Mlp::ActivationViews views;
    for (int d : sizes) store.emplace_back(Matrix::Constant(d, cols, std::nan("")));
    for (Matrix& a : store) {
      sink.d.emplace_back(a.data(), a.rows(), a.cols());
      views.emplace_back(a.data(), a.rows(), a.cols());
    }
    LearnedPolicyWorkspace other;
    EXPECT_EQ(pol.Logits(X, H, &other, &sink), ws.logits);
    Vector from_store = Vector::Zero(pol.num_params());
    LearnedPolicyWorkspace grad_ws;
    pol.BackwardLogits(W, &grad_ws, from_store, &views);
    EXPECT_EQ(from_store, grad);
  }
  const double worst = WorstLogitsGradientError(pol, theta, X, H, W, grad);
  // Central differences of a piecewise-linear network: error O(h^2) away from ReLU kinks.
  EXPECT_LT(worst, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(
    Variants, LearnedPolicyGradient,
    ::testing::Values(Case{Architecture::kCentral, InputFeatures::kScaleInvariant, 1, false},
                      Case{Architecture::kCentral, InputFeatures::kRaw, 2, true},
                      Case{Architecture::kPerPlant, InputFeatures::kScaleInvariant, 1, false},
                      Case{Architecture::kPerPlant, InputFeatures::kRaw, 2, false},
                      Case{Architecture::kCentral, InputFeatures::kScaleInvariant, 1, false, true},
                      Case{Architecture::kPerPlant, InputFeatures::kScaleInvariant, 1, false, true}));

// The REINFORCE chain: S = sum_n w_n log pi(a_n | mu_n(theta), sigma) with the Gaussian head's
// gradient backpropagated through the policy, against central differences in theta (a fixed).
TEST(LearnedPolicy, LogProbGradientThroughTheNetworkMatchesFiniteDifferences) {
  const int m = 3, N = 6;
  LearnedPolicyConfig cfg;
  cfg.hidden = {6, 5};
  cfg.unused_power_logit = true;
  LearnedPolicy pol(PlantLayout(m, 1), cfg);
  pol.Initialize(4);
  Vector theta = pol.params() + 0.3 * TestNormals(static_cast<int>(pol.num_params()), 1, 6, 1.0);
  pol.set_params(theta);
  const Matrix X = TestNormals(m, N, 9, 2.0), H = TestNormals(m, N, 10, 1.0).cwiseAbs();
  pol.FitNormalisation(X, H);
  const GaussianSoftmaxHead& head = pol.head();
  const int k = head.k();
  const Matrix log_std = Matrix::Constant(k, 1, std::log(0.4));
  const Vector w = TestNormals(N, 1, 11, 1.0);
  const Matrix z = TestNormals(k, N, 12, 1.0);
  LearnedPolicyWorkspace ws;
  Matrix a(k, N), dmu(k, N), dls(k, 1);
  head.Sample(pol.Logits(X, H, &ws), log_std, z, a);
  head.LogProbGradient(a, ws.logits, log_std, w, dmu, dls);
  Vector grad = Vector::Zero(pol.num_params());
  pol.BackwardLogits(dmu, &ws, grad);
  auto objective = [&](const Vector& t) {
    pol.set_params(t);
    Vector lp(N);
    head.LogProb(a, pol.Logits(X, H, &ws), log_std, lp);
    return w.dot(lp);
  };
  Vector fd(grad.size());
  for (Eigen::Index j = 0; j < grad.size(); ++j) {
    Vector tp = theta, tm = theta;
    tp[j] += 1e-6;
    tm[j] -= 1e-6;
    fd[j] = (objective(tp) - objective(tm)) / 2e-6;
  }
  EXPECT_LT((grad - fd).norm() / fd.norm(), 1e-6);
}

TEST(LearnedPolicy, ScaleInvariantFeaturesIgnoreTheOverallScaleExceptThroughLogScale) {
  LearnedPolicyConfig cfg;
  cfg.hidden = {8};
  LearnedPolicy pol(PlantLayout(3, 1), cfg);
  pol.Initialize(3);
  Matrix X(3, 2);
  X.col(0) << 1.0, -2.0, 0.5;
  X.col(1) = 10.0 * X.col(0);
  Matrix H = Matrix::Ones(3, 2);
  LearnedPolicyWorkspace ws;
  pol.Logits(X, H, &ws);
  // Features: |x_j| / ||x|| equal for both columns, log ||x|| differs by log 10.
  EXPECT_TRUE(ws.features.topRows(3).col(0).isApprox(ws.features.topRows(3).col(1), 1e-15));
  EXPECT_NEAR(ws.features(3, 1) - ws.features(3, 0), std::log(10.0), 1e-12);
  EXPECT_NEAR(ws.features(0, 0), 1.0 / std::sqrt(5.25), 1e-15);
}

TEST(LearnedPolicy, MeanActionAllocationRespectsTheBudget) {
  for (bool unused : {false, true}) {
    LearnedPolicyConfig cfg;
    cfg.unused_power_logit = unused;
    LearnedPolicy pol(PlantLayout(5, 1), cfg);
    pol.Initialize(9);
    const Matrix X = TestNormals(5, 20, 7, 3.0), H = TestNormals(5, 20, 8, 1.0);
    Matrix P(5, 20);
    pol.Allocate(X, H, P);
    EXPECT_GE(P.minCoeff(), 0.0);
    for (int e = 0; e < 20; ++e) {
      if (unused)
        EXPECT_LE(P.col(e).sum(), 3.0 * (1 + 1e-12));
      else
        EXPECT_NEAR(P.col(e).sum(), 3.0, 1e-12);
    }
  }
}

// policy.time_input: Allocate at step t is the mean action of the logits of [h_obs; (H - t) / H],
// the feature computed here by hand; the time is the last raw feature (of every plant for the
// per-plant and deep-set networks), it changes the allocation, and without the input the step
// does not.
TEST(LearnedPolicy, TimeInputIsTheFractionOfTheHorizonStillToGo) {
  const int m = 3, N = 6, horizon = 40;
  const Matrix X = TestNormals(m, N, 21, 2.0), H = TestNormals(m, N, 22, 1.0).cwiseAbs();
  for (Architecture a : {Architecture::kCentral, Architecture::kPerPlant, Architecture::kDeepSet}) {
    SCOPED_TRACE(ToString(a));
    LearnedPolicyConfig cfg;
    cfg.architecture = a;
    cfg.hidden = {8};
    LearnedPolicyConfig timed = cfg;
    timed.time_input = true;
    timed.time_horizon = horizon;
    LearnedPolicy plain(PlantLayout(m, 1), cfg), pol(PlantLayout(m, 1), timed);
    plain.Initialize(4);
    pol.Initialize(4);
    pol.set_params(pol.params() + 0.5 * TestNormals(static_cast<int>(pol.num_params()), 1, 23, 1.0));
    EXPECT_EQ(pol.fading_rows(), m + 1);
    EXPECT_EQ(pol.feature_dim(), plain.feature_dim() + 1);
    Matrix first(m, N);
    for (int t : {0, 17, 39}) {
      Matrix P(m, N), Q(m, N), ref(m, N);
      pol.Allocate(Observation(X, H, t), P);
      Matrix stacked(m + 1, N);
      stacked.topRows(m) = H;
      stacked.row(m).setConstant(static_cast<double>(horizon - t) / horizon);
      LearnedPolicyWorkspace ws;
      const Matrix mu = pol.Logits(X, stacked, &ws);
      const Eigen::Index last = ws.features.rows() - 1;
      for (Eigen::Index c = 0; c < ws.features.cols(); ++c)
        EXPECT_EQ(ws.features(last, c), static_cast<double>(horizon - t) / horizon);
      pol.head().MeanPower(mu, ref);
      EXPECT_EQ(P, ref);
      plain.Allocate(Observation(X, H, t), Q);
      Matrix q0(m, N);
      plain.Allocate(Observation(X, H, 0), q0);
      EXPECT_EQ(Q, q0);
      if (t == 0) first = P;
      else EXPECT_GT((P - first).cwiseAbs().maxCoeff(), 1e-6);
    }
  }
}

// policy.log_fading: the features of every architecture are those without it but for the fading
// entries, which are ln(max(h_obs, kLogFadingFloor)) computed here by hand (with and without the
// time input, whose row stays as it is, and for observations <= 0, which a noisy channel estimate
// can give); the allocation is the head's mean action of those logits.
// Row of plant i's (current) fading in column c of the features, and the column, for sample e.
struct Slot {
  Eigen::Index row, col;
};
Slot FadingSlot(const LearnedPolicy& pol, Architecture a, int m, int i, int e, bool timed) {
  const int f = pol.feature_dim(), tt = timed ? 1 : 0;
  if (a == Architecture::kCentral) return {f - tt - m + i, e};
  return {f - 1 - tt, Eigen::Index{e} * m + i};
}

TEST(LogFading, FeaturesAreTheLogOfTheObservedFadingAndNothingElseChanges) {
  const int m = 3, N = 5;
  const Matrix X = TestNormals(m, N, 31, 2.0);
  Matrix H = TestNormals(m, N, 32, 1.0).cwiseAbs();
  H(0, 1) = 0.0;    // a noisy estimate can be 0 ...
  H(2, 3) = -0.25;  // ... or negative: both enter as ln(floor)
  for (Architecture a : {Architecture::kCentral, Architecture::kPerPlant, Architecture::kDeepSet})
    for (bool timed : {false, true}) {
      SCOPED_TRACE(std::string(ToString(a)) + (timed ? " with the time input" : ""));
      LearnedPolicyConfig cfg;
      cfg.architecture = a;
      cfg.hidden = {8};
      cfg.time_input = timed;
      cfg.time_horizon = timed ? 20 : 0;
      LearnedPolicyConfig logged = cfg;
      logged.log_fading = true;
      LearnedPolicy plain(PlantLayout(m, 1), cfg), pol(PlantLayout(m, 1), logged);
      plain.Initialize(6);
      pol.Initialize(6);
      pol.set_params(pol.params() + 0.5 * TestNormals(static_cast<int>(pol.num_params()), 1, 33, 1.0));
      ASSERT_EQ(pol.feature_dim(), plain.feature_dim());
      Matrix Hs(pol.fading_rows(), N);
      Hs.topRows(m) = H;
      if (timed) Hs.row(m).setConstant(0.35);
      LearnedPolicyWorkspace wp, wl;
      plain.Logits(X, Hs, &wp);
      pol.Logits(X, Hs, &wl);
      Matrix expected = wp.features;
      for (int e = 0; e < N; ++e)
        for (int i = 0; i < m; ++i) {
          const Slot s = FadingSlot(pol, a, m, i, e, timed);
          ASSERT_EQ(wp.features(s.row, s.col), H(i, e));  // the slot holds this fading
          expected(s.row, s.col) = std::log(std::max(H(i, e), kLogFadingFloor));
        }
      EXPECT_EQ(wl.features, expected);
      const Slot zero = FadingSlot(pol, a, m, 0, 1, timed);
      EXPECT_EQ(wl.features(zero.row, zero.col), std::log(1e-6));
      if (timed) {
        EXPECT_EQ(wl.features(pol.feature_dim() - 1, 0), 0.35);
      }
      // Allocate at step 7: the mean action of the logits of these features (the time row then
      // holds (20 - 7) / 20).
      Matrix P(m, N), ref(m, N);
      pol.Allocate(Observation(X, H, 7), P);
      if (timed) Hs.row(m).setConstant((20.0 - 7.0) / 20.0);
      LearnedPolicyWorkspace w2;
      pol.head().MeanPower(pol.Logits(X, Hs, &w2), ref);
      EXPECT_EQ(P, ref);
    }
}

// learner.policy.log_state: the features are the plain ones except each scalar plant's state
// entry, which is ln(max(|plain entry|, kLogStateFloor)) computed here by hand (|x_i| / s with the
// scale-invariant features, x_i with the raw ones; a state of 0 enters as ln(floor)); a vector
// plant's entries are left as they are.
TEST(LogState, ScalarPlantsStateFeaturesAreTheirLogAndNothingElseChanges) {
  const int m = 3, N = 4;
  Matrix X = TestNormals(m, N, 41, 2.0);
  X(1, 2) = 0.0;
  const Matrix H = TestNormals(m, N, 42, 1.0).cwiseAbs();
  for (Architecture a : {Architecture::kCentral, Architecture::kPerPlant, Architecture::kDeepSet})
    for (InputFeatures feat : {InputFeatures::kScaleInvariant, InputFeatures::kRaw}) {
      SCOPED_TRACE(std::string(ToString(a)) + " " + ToString(feat));
      LearnedPolicyConfig cfg;
      cfg.architecture = a;
      cfg.features = feat;
      cfg.hidden = {8};
      LearnedPolicyConfig logged = cfg;
      logged.log_state = true;
      LearnedPolicy plain(PlantLayout(m, 1), cfg), pol(PlantLayout(m, 1), logged);
      plain.Initialize(6);
      pol.Initialize(6);
      ASSERT_EQ(pol.feature_dim(), plain.feature_dim());
      LearnedPolicyWorkspace wp, wl;
      plain.Logits(X, H, &wp);
      pol.Logits(X, H, &wl);
      Matrix expected = wp.features;
      for (int e = 0; e < N; ++e)
        for (int i = 0; i < m; ++i) {
          const Eigen::Index row = a == Architecture::kCentral ? i : 0, col = a == Architecture::kCentral ? e : e * m + i;
          // The slot holds this plant's state: x_i, or |x_i| / s with s the (RMS for the deep set) norm.
          const double s = feat == InputFeatures::kRaw ? 1.0
                                                       : X.col(e).norm() / (a == Architecture::kDeepSet ? std::sqrt(3.0) : 1.0);
          const double plain_entry = feat == InputFeatures::kRaw ? X(i, e) : std::abs(X(i, e)) / s;
          ASSERT_NEAR(wp.features(row, col), plain_entry, 1e-15 * (1 + std::abs(plain_entry)));
          expected(row, col) = std::log(std::max(std::abs(wp.features(row, col)), kLogStateFloor));
        }
      EXPECT_EQ(wl.features, expected);
      const Eigen::Index zero_col = a == Architecture::kCentral ? 2 : 2 * m + 1, zero_row = a == Architecture::kCentral ? 1 : 0;
      EXPECT_EQ(wl.features(zero_row, zero_col), std::log(1e-6));
    }
  // A vector plant beside a scalar one (central): its entries as they are, the scalar one's log.
  SystemLayout l = PlantLayout(2, 1);
  l.plants[1].dim = 2;
  l.plants[1].x_op = Vector::Zero(2);
  l.plants[1].Q = Matrix::Identity(2, 2);
  l.state_dim = 3;
  LearnedPolicyConfig cfg;
  cfg.hidden = {8};
  LearnedPolicyConfig logged = cfg;
  logged.log_state = true;
  LearnedPolicy plain(l, cfg), pol(l, logged);
  const Matrix Xv = TestNormals(3, 2, 43, 1.0), Hv = TestNormals(2, 2, 44, 1.0).cwiseAbs();
  LearnedPolicyWorkspace wp, wl;
  plain.Logits(Xv, Hv, &wp);
  pol.Logits(Xv, Hv, &wl);
  Matrix expected = wp.features;
  for (int e = 0; e < 2; ++e) expected(0, e) = std::log(std::abs(wp.features(0, e)));
  EXPECT_EQ(wl.features, expected);
}

TEST(LearnedPolicy, TimeInputNeedsTheTrainingHorizonAndNothingElseSetsIt) {
  LearnedPolicyConfig cfg;
  cfg.time_input = true;  // horizon 0: not set by a trainer
  EXPECT_NO_THROW(cfg.Validate());  // a learner section read before the horizon is known
  EXPECT_THROW(LearnedPolicy(PlantLayout(2, 1), cfg), InputError);
  cfg.time_horizon = -1;
  EXPECT_THROW(cfg.Validate(), InputError);
  cfg.time_input = false;
  cfg.time_horizon = 5;
  EXPECT_THROW(cfg.Validate(), InputError);
}

TEST(LearnedPolicy, PerPlantNeedsOneStateDimension) {
  SystemLayout l = PlantLayout(2, 1);
  l.plants[1].dim = 2;
  l.plants[1].x_op = Vector::Zero(2);
  l.plants[1].Q = Matrix::Identity(2, 2);
  l.state_dim = 3;
  LearnedPolicyConfig cfg;
  cfg.architecture = Architecture::kPerPlant;
  EXPECT_THROW(LearnedPolicy(l, cfg), InputError);
}

}  // namespace
}  // namespace wcs::policy

// The learned policy's heads and action modes: the Dirichlet head's training gradient through the
// network against finite differences of the exact log-density, its mean action, and sampled
// actions (both heads) against expectations estimated independently here, on their own random
// numbers (std::mt19937_64, std::gamma_distribution, std::normal_distribution).

#include "wcs/policy/learned_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <random>
#include <string>

#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::policy {
namespace {

SystemLayout Layout(int m, int dim) {
  SystemLayout l;
  for (int i = 0; i < m; ++i) {
    PlantSlot s;
    s.name = "p" + std::to_string(i);
    s.offset = i * dim;
    s.dim = dim;
    s.x_op = Vector::Zero(dim);
    s.Q = Matrix::Identity(dim, dim);
    l.plants.push_back(s);
  }
  l.state_dim = m * dim;
  l.p_max = 3.0;
  return l;
}

Matrix RandomMatrix(int rows, int cols, std::uint64_t seed, double scale) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> normal;
  Matrix M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = scale * normal(gen);
  return M;
}

// Independent of the code under test: softplus(u) + 1e-3, and the log-density of Dir(alpha) at y.
double Softplus(double u) { return std::log1p(std::exp(u)) + 1e-3; }
double DirichletLogDensity(const Vector& log_y, const Vector& alpha) {
  double s = std::lgamma(alpha.sum());
  for (Eigen::Index i = 0; i < alpha.size(); ++i) s += (alpha[i] - 1.0) * log_y[i] - std::lgamma(alpha[i]);
  return s;
}

struct Case {
  Architecture architecture;
  bool unused;
};

void PrintTo(const Case& c, std::ostream* os) { *os << ToString(c.architecture) << (c.unused ? "+unused" : ""); }

class DirichletTrainingGradient : public ::testing::TestWithParam<Case> {};

// The learner's surrogate S(theta) = sum_n w_n log Dir(y_n; softplus(u_n(theta)) + 1e-3) at fixed
// draws y_n: DirichletHead::LogProbGradient passed through BackwardLogits (what rl::Trainer does)
// must be dS/dtheta, checked by central differences of S (computed here from lgamma) in every
// parameter.
TEST_P(DirichletTrainingGradient, MatchesFiniteDifferencesOfTheLogDensityThroughTheNetwork) {
  const Case c = GetParam();
  const int m = 3, N = 5;
  LearnedPolicyConfig cfg;
  cfg.architecture = c.architecture;
  cfg.hidden = {6, 5};
  cfg.embedding_dim = 2;
  cfg.unused_power_logit = c.unused;
  cfg.head = PolicyHead::kDirichlet;
  LearnedPolicy pol(Layout(m, 1), cfg);
  ASSERT_NE(pol.dirichlet(), nullptr);
  pol.Initialize(3);
  const Vector theta = pol.params() + 0.3 * RandomMatrix(static_cast<int>(pol.num_params()), 1, 5, 1.0);
  pol.set_params(theta);
  const Matrix x = RandomMatrix(m, N, 7, 1.5), h = RandomMatrix(m, N, 8, 1.0).cwiseAbs();
  const int k = pol.k();
  // Fixed draws: log y of a point inside the simplex per column.
  Matrix log_y(k, N);
  {
    const Matrix g = RandomMatrix(k, N, 9, 1.0).array().exp();
    for (int n = 0; n < N; ++n) log_y.col(n) = (g.col(n) / g.col(n).sum()).array().log();
  }
  const Vector w = RandomMatrix(N, 1, 10, 1.0);
  auto surrogate = [&](const Vector& th) {
    pol.set_params(th);
    LearnedPolicyWorkspace ws;
    const Matrix u = pol.Logits(x, h, &ws);
    double s = 0.0;
    for (int n = 0; n < N; ++n) s += w[n] * DirichletLogDensity(log_y.col(n), u.col(n).unaryExpr(&Softplus));
    return s;
  };
  pol.set_params(theta);
  LearnedPolicyWorkspace ws;
  const Matrix u = pol.Logits(x, h, &ws);
  Matrix du(k, N);
  pol.dirichlet()->LogProbGradient(log_y, u, w, du);
  Vector grad = Vector::Zero(pol.num_params());
  pol.BackwardLogits(du, &ws, grad);
  const double eps = 1e-6;
  for (Eigen::Index j = 0; j < theta.size(); ++j) {
    Vector tp = theta, tm = theta;
    tp[j] += eps;
    tm[j] -= eps;
    const double fd = (surrogate(tp) - surrogate(tm)) / (2 * eps);
    EXPECT_NEAR(grad[j], fd, 1e-6 * std::max(1.0, std::abs(fd))) << "parameter " << j;
  }
}

INSTANTIATE_TEST_SUITE_P(Architectures, DirichletTrainingGradient,
                         ::testing::Values(Case{Architecture::kCentral, false}, Case{Architecture::kCentral, true},
                                           Case{Architecture::kPerPlant, false}, Case{Architecture::kDeepSet, false},
                                           Case{Architecture::kDeepSet, true}),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           std::string name = ToString(param_info.param.architecture);
                           for (char& ch : name)
                             if (ch == '-') ch = '_';
                           return name + (param_info.param.unused ? "_unused" : "");
                         });

LearnedPolicy MakePolicy(PolicyHead head, bool unused, std::uint64_t seed, double spread) {
  LearnedPolicyConfig cfg;
  cfg.hidden = {8};
  cfg.unused_power_logit = unused;
  cfg.head = head;
  LearnedPolicy pol(Layout(3, 1), cfg);
  pol.Initialize(seed);
  // Away from the near-equal initial split, so the expectations below are not trivial.
  pol.set_params(pol.params() + spread * RandomMatrix(static_cast<int>(pol.num_params()), 1, seed + 1, 1.0));
  return pol;
}

TEST(LearnedPolicyDirichletHead, MeanActionIsPmaxTimesAlphaOverAlphaZero) {
  const LearnedPolicy pol = MakePolicy(PolicyHead::kDirichlet, true, 4, 0.5);
  const Matrix x = RandomMatrix(3, 6, 1, 2.0), h = RandomMatrix(3, 6, 2, 1.0).cwiseAbs();
  LearnedPolicyWorkspace ws;
  const Matrix u = pol.Logits(x, h, &ws);
  Matrix p(3, 6);
  pol.Allocate(Observation(x, h), p);
  for (int n = 0; n < 6; ++n) {
    const Vector alpha = u.col(n).unaryExpr(&Softplus);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(p(i, n), 3.0 * alpha[i] / alpha.sum(), 1e-12);
    EXPECT_LT(p.col(n).sum(), 3.0);  // the unused-power entry keeps a share
  }
}

// Many episodes at one fixed observation: column e is episode e of the seed, so the sampled
// allocations are independent draws of the head at that state. Their mean must match the
// expectation estimated here from independent draws, within 4 combined standard errors.
Matrix SampledAllocations(const LearnedPolicy& pol, const Vector& x, const Vector& h, int n, int step,
                          std::uint64_t first, std::uint64_t seed) {
  const Matrix X = x.replicate(1, n), H = h.replicate(1, n);
  Matrix p(pol.m(), n);
  pol.Allocate(Observation(X, H, step, first, seed), p);
  return p;
}

void ExpectSameMean(const Matrix& a, const Matrix& b) {
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    const double ma = a.row(i).mean(), mb = b.row(i).mean();
    const double va = (a.row(i).array() - ma).square().sum() / (a.cols() - 1);
    const double vb = (b.row(i).array() - mb).square().sum() / (b.cols() - 1);
    const double se = std::sqrt(va / a.cols() + vb / b.cols());
    EXPECT_GT(se, 0.0);
    EXPECT_NEAR(ma, mb, 4.0 * se) << "plant " << i;
  }
}

TEST(LearnedPolicySampledActions, DirichletDrawsAverageToTheDirichletMean) {
  LearnedPolicy pol = MakePolicy(PolicyHead::kDirichlet, true, 5, 0.5);
  const Vector x = RandomMatrix(3, 1, 3, 2.0), h = RandomMatrix(3, 1, 4, 1.0).cwiseAbs();
  LearnedPolicyWorkspace ws;
  const Vector alpha = pol.Logits(x, h, &ws).col(0).unaryExpr(&Softplus);
  pol.set_action(ActionMode::kSample);
  const int n = 20000;
  const Matrix sampled = SampledAllocations(pol, x, h, n, 3, 0, 11);
  // Independent draws: y = G / sum G, G_i ~ Gamma(alpha_i, 1) from the standard library.
  std::mt19937_64 gen(99);
  Matrix reference(3, n);
  for (int e = 0; e < n; ++e) {
    Vector g(alpha.size());
    for (Eigen::Index i = 0; i < alpha.size(); ++i) g[i] = std::gamma_distribution<double>(alpha[i], 1.0)(gen);
    reference.col(e) = 3.0 * g.head(3) / g.sum();
  }
  ExpectSameMean(sampled, reference);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(reference.row(i).mean(), 3.0 * alpha[i] / alpha.sum(), 0.05);
  EXPECT_TRUE((sampled.array() >= 0).all());
  EXPECT_TRUE((sampled.colwise().sum().array() <= 3.0 + 1e-12).all());
}

TEST(LearnedPolicySampledActions, GaussianSoftmaxDrawsAverageToTheExpectedSoftmaxOfTheNoisyLogits) {
  LearnedPolicy pol = MakePolicy(PolicyHead::kGaussianSoftmax, false, 6, 0.5);
  const Vector x = RandomMatrix(3, 1, 5, 2.0), h = RandomMatrix(3, 1, 6, 1.0).cwiseAbs();
  LearnedPolicyWorkspace ws;
  const Vector mu = pol.Logits(x, h, &ws).col(0);
  const double sigma = 0.7;
  pol.set_action(ActionMode::kSample, sigma);
  const int n = 20000;
  const Matrix sampled = SampledAllocations(pol, x, h, n, 2, 100, 12);
  // Independent: E[p_max softmax(mu + sigma z)] from std::normal_distribution draws.
  std::mt19937_64 gen(7);
  std::normal_distribution<double> normal;
  Matrix reference(3, n);
  for (int e = 0; e < n; ++e) {
    Vector a(3);
    for (int i = 0; i < 3; ++i) a[i] = mu[i] + sigma * normal(gen);
    const Vector ex = (a.array() - a.maxCoeff()).exp();
    reference.col(e) = 3.0 * ex / ex.sum();
  }
  ExpectSameMean(sampled, reference);
  // Sampled actions are not the mean action.
  Matrix mean(3, 1);
  pol.set_action(ActionMode::kMean);
  pol.Allocate(Observation(x, h), mean);
  EXPECT_GT((sampled.col(0) - mean.col(0)).norm(), 1e-6);
}

// The draws are a function of (seed, episode, step) alone: a batch split in two (as threads and
// chunks split it) gives the same allocations; another step or seed gives others.
TEST(LearnedPolicySampledActions, DependOnlyOnSeedEpisodeAndStep) {
  for (PolicyHead head : {PolicyHead::kDirichlet, PolicyHead::kGaussianSoftmax}) {
    LearnedPolicy pol = MakePolicy(head, false, 8, 0.3);
    pol.set_action(ActionMode::kSample, 0.5);
    const Matrix x = RandomMatrix(3, 10, 13, 2.0), h = RandomMatrix(3, 10, 14, 1.0).cwiseAbs();
    Matrix whole(3, 10), left(3, 4), right(3, 6), other_step(3, 10), other_seed(3, 10);
    pol.Allocate(Observation(x, h, 5, 40, 3), whole);
    pol.Allocate(Observation(x.leftCols(4), h.leftCols(4), 5, 40, 3), left);
    pol.Allocate(Observation(x.rightCols(6), h.rightCols(6), 5, 44, 3), right);
    pol.Allocate(Observation(x, h, 6, 40, 3), other_step);
    pol.Allocate(Observation(x, h, 5, 40, 4), other_seed);
    EXPECT_EQ(whole.leftCols(4), left) << ToString(head);
    EXPECT_EQ(whole.rightCols(6), right) << ToString(head);
    EXPECT_NE(whole, other_step) << ToString(head);
    EXPECT_NE(whole, other_seed) << ToString(head);
  }
}

// With fewer channels than plants: a sampled choice of N plants (the Gumbel top-N of the policy
// stream) and a sampled power split among them; exactly N plants transmit and spend p_max.
TEST(LearnedPolicySampledActions, TheSchedulingHeadSamplesItsChoiceAndSplit) {
  SystemLayout l = Layout(4, 1);
  l.channels = 2;
  LearnedPolicyConfig cfg;
  cfg.hidden = {8};
  LearnedPolicy pol(l, cfg);
  pol.Initialize(3);
  const Matrix x = RandomMatrix(4, 400, 21, 2.0), h = RandomMatrix(4, 400, 22, 1.0).cwiseAbs();
  Matrix mean(4, 400), a(4, 400), b(4, 400);
  pol.Allocate(Observation(x, h, 1, 0, 5), mean);
  pol.set_action(ActionMode::kSample, 0.5);
  pol.Allocate(Observation(x, h, 1, 0, 5), a);
  pol.Allocate(Observation(x, h, 1, 0, 5), b);
  EXPECT_EQ(a, b);
  int chosen_differently = 0;
  for (int n = 0; n < 400; ++n) {
    EXPECT_EQ((a.col(n).array() > 0).count(), 2);
    EXPECT_NEAR(a.col(n).sum(), 3.0, 1e-12);
    chosen_differently += ((a.col(n).array() > 0) != (mean.col(n).array() > 0)).any() ? 1 : 0;
  }
  EXPECT_GT(chosen_differently, 0);
}

TEST(LearnedPolicySampledActions, GaussianSoftmaxNeedsAPositiveStd) {
  LearnedPolicy pol = MakePolicy(PolicyHead::kGaussianSoftmax, false, 8, 0.3);
  EXPECT_THROW(pol.set_action(ActionMode::kSample, 0.0), InputError);
  pol.set_action(ActionMode::kSample, 0.2);
  EXPECT_EQ(pol.action_std(), 0.2);
  LearnedPolicy dir = MakePolicy(PolicyHead::kDirichlet, false, 8, 0.3);
  dir.set_action(ActionMode::kSample);  // the Dirichlet's spread is in alpha
  EXPECT_EQ(dir.action_mode(), ActionMode::kSample);
}

TEST(LearnedPolicyDirichletHead, IsRefusedWithTheSchedulingHead) {
  SystemLayout l = Layout(3, 1);
  l.channels = 2;
  LearnedPolicyConfig cfg;
  cfg.head = PolicyHead::kDirichlet;
  EXPECT_THROW(LearnedPolicy(l, cfg), InputError);
  cfg.head = PolicyHead::kGaussianSoftmax;
  EXPECT_NO_THROW(LearnedPolicy(l, cfg));
}

TEST(LearnedPolicyHeads, NamesRoundTrip) {
  for (PolicyHead h : {PolicyHead::kGaussianSoftmax, PolicyHead::kDirichlet}) {
    PolicyHead back;
    ASSERT_TRUE(ParsePolicyHead(ToString(h), &back));
    EXPECT_EQ(back, h);
  }
  PolicyHead h;
  EXPECT_FALSE(ParsePolicyHead("beta", &h));
  ActionMode a;
  EXPECT_TRUE(ParseActionMode("sample", &a));
  EXPECT_EQ(a, ActionMode::kSample);
  EXPECT_FALSE(ParseActionMode("median", &a));
}

}  // namespace
}  // namespace wcs::policy

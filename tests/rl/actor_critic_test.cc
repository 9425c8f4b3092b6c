// The critic, GAE and PPO: GAE against a direct double sum (and its lambda = 1 and lambda = 0
// special cases), the critic's and the clipped surrogate's gradients against central finite
// differences, PPO's first step against the policy-gradient step, thread-count identity and
// learning (paired against the initial policy).

#include <cmath>
#include <cstdio>
#include <cstring>

#include <gtest/gtest.h>

#include "wcs/common/random.h"
#include "wcs/rl/critic.h"
#include "wcs/rl/ppo.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "wcs/rl/simulate.h"
#include "small_training.h"

namespace wcs::rl {
namespace {

Matrix RandomMatrix(Eigen::Index r, Eigen::Index c, std::uint64_t seed) {
  random::RandomStream rs(seed, random::Purpose::kTraining, 0, 0);
  Matrix m(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) m(i, j) = rs.Normal();
  return m;
}

TEST(Gae, EqualsTheDirectSumOfDiscountedTdErrors) {
  const Matrix u = RandomMatrix(3, 7, 1), V = RandomMatrix(3, 7, 2);
  const double gamma = 0.9, lambda = 0.7;
  Matrix A;
  Gae(u, V, gamma, lambda, &A);
  for (int e = 0; e < 3; ++e)
    for (int t = 0; t < 7; ++t) {
      double ref = 0.0;
      for (int l = 0; t + l < 7; ++l) {
        const double v_next = t + l + 1 < 7 ? V(e, t + l + 1) : 0.0;
        ref += std::pow(gamma * lambda, l) * (u(e, t + l) + gamma * v_next - V(e, t + l));
      }
      EXPECT_NEAR(A(e, t), ref, 1e-12);
    }
}

TEST(Gae, WithLambdaOneIsTheDiscountedReturnMinusV) {
  const Matrix u = RandomMatrix(2, 6, 3), V = RandomMatrix(2, 6, 4);
  Matrix A;
  Gae(u, V, 0.95, 1.0, &A);
  for (int e = 0; e < 2; ++e)
    for (int t = 0; t < 6; ++t) {
      double G = 0.0;
      for (int j = t; j < 6; ++j) G += std::pow(0.95, j - t) * u(e, j);
      EXPECT_NEAR(A(e, t), G - V(e, t), 1e-12);
    }
}

TEST(Gae, WithLambdaZeroIsTheTdError) {
  const Matrix u = RandomMatrix(2, 5, 5), V = RandomMatrix(2, 5, 6);
  Matrix A;
  Gae(u, V, 0.8, 0.0, &A);
  for (int e = 0; e < 2; ++e)
    for (int t = 0; t < 5; ++t)
      EXPECT_NEAR(A(e, t), u(e, t) + (t + 1 < 5 ? 0.8 * V(e, t + 1) : 0.0) - V(e, t), 1e-14);
}

policy::SystemLayout Layout() {
  policy::SystemLayout l;
  const int offsets[] = {0, 1, 3}, dims[] = {1, 2, 1};
  for (int i = 0; i < 3; ++i) {
    policy::PlantSlot p;
    p.name = "p" + std::to_string(i);
    p.offset = offsets[i];
    p.dim = dims[i];
    p.x_op = Vector::Zero(dims[i]);
    p.Q = Matrix::Identity(dims[i], dims[i]);
    l.plants.push_back(p);
  }
  l.state_dim = 4;
  l.p_max = 2.0;
  return l;
}

TEST(Critic, LossGradientMatchesCentralFiniteDifferences) {
  Critic critic(Layout(), 10, {8, 6});
  critic.Initialize(3);
  const Matrix x = RandomMatrix(4, 12, 7), h = RandomMatrix(3, 12, 8).array().abs();
  Matrix f(critic.feature_dim(), 12);
  for (int b = 0; b < 3; ++b) critic.Features(x.middleCols(4 * b, 4), h.middleCols(4 * b, 4), 3 * b, f.middleCols(4 * b, 4));
  EXPECT_NEAR(f(critic.feature_dim() - 1, 4), 0.7, 1e-15);  // steps to go (10 - 3) / 10
  Vector y = RandomMatrix(12, 1, 9).col(0) * 5.0;
  Vector w = Vector::Constant(12, 1.0 / 12);
  w[5] = 0.0;
  critic.Fit(f, y, w);
  // Move off the near-zero output layer so every layer's gradient is exercised.
  Eigen::VectorXd theta = critic.params() + 0.3 * RandomMatrix(critic.num_params(), 1, 10).col(0);
  critic.set_params(theta);
  policy::MlpWorkspace ws;
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(critic.num_params());
  critic.Loss(f, y, w, &ws, &grad);
  const double h_fd = 1e-6;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[i] += h_fd;
    tm[i] -= h_fd;
    critic.set_params(tp);
    const double lp = critic.Loss(f, y, w, &ws, nullptr);
    critic.set_params(tm);
    const double lm = critic.Loss(f, y, w, &ws, nullptr);
    EXPECT_NEAR(grad[i], (lp - lm) / (2 * h_fd), 1e-6 * (1.0 + std::abs(grad[i]))) << "parameter " << i;
  }
}

TEST(Critic, ValuesAreInTargetUnitsAfterTheFit) {
  // A fresh critic (output near 0 in normalised units) predicts the mean target.
  Critic critic(Layout(), 10, {8});
  critic.Initialize(4);
  const Matrix f = RandomMatrix(critic.feature_dim(), 50, 11);
  const Vector y = Vector::Constant(50, 40.0) + RandomMatrix(50, 1, 12).col(0);
  critic.Fit(f, y, Vector::Ones(50));
  policy::MlpWorkspace ws;
  Vector v(50);
  critic.Values(f, &ws, v);
  EXPECT_NEAR(v.mean(), y.mean(), 0.2);
}

struct PpoCase {
  policy::SystemLayout layout = Layout();
  policy::LearnedPolicy policy{layout, [] {
                                 policy::LearnedPolicyConfig c;
                                 c.hidden = {8, 8};
                                 c.unused_power_logit = true;
                                 return c;
                               }()};
  Matrix x, h, a, mu_old;
  Vector w;
  double sigma = 0.4;
  PpoCase() {
    policy.Initialize(5);
    x = RandomMatrix(4, 30, 13);
    h = RandomMatrix(3, 30, 14).array().abs();
    policy.FitNormalisation(x, h);
    Eigen::VectorXd theta = policy.params() + 0.2 * RandomMatrix(policy.num_params(), 1, 15).col(0);
    policy.set_params(theta);
    policy::LearnedPolicyWorkspace ws;
    mu_old = policy.Logits(x, h, &ws);
    a = mu_old + sigma * RandomMatrix(policy.k(), 30, 16);
    w = RandomMatrix(30, 1, 17).col(0) / 30.0;
  }
};

TEST(PpoSurrogate, GradientMatchesCentralFiniteDifferencesWithSomeSamplesClipped) {
  PpoCase c;
  // Away from theta_old, so ratios differ from 1 and the clip is active for some samples.
  const Eigen::VectorXd theta = c.policy.params() + 0.05 * RandomMatrix(c.policy.num_params(), 1, 18).col(0);
  c.policy.set_params(theta);
  policy::LearnedPolicyWorkspace ws;
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(c.policy.num_params());
  Eigen::Ref<Vector> g(grad);
  int clipped = 0;
  const double clip = 0.05;
  PpoSurrogate(c.policy, c.x, c.h, c.a, c.mu_old, c.sigma, c.w, clip, &ws, &g, &clipped);
  EXPECT_GT(clipped, 0);
  EXPECT_LT(clipped, 30);
  const double h_fd = 1e-6;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[i] += h_fd;
    tm[i] -= h_fd;
    c.policy.set_params(tp);
    const double lp = PpoSurrogate(c.policy, c.x, c.h, c.a, c.mu_old, c.sigma, c.w, clip, &ws, nullptr);
    c.policy.set_params(tm);
    const double lm = PpoSurrogate(c.policy, c.x, c.h, c.a, c.mu_old, c.sigma, c.w, clip, &ws, nullptr);
    EXPECT_NEAR(grad[i], (lp - lm) / (2 * h_fd), 1e-6 * (1.0 + std::abs(grad[i]))) << "parameter " << i;
  }
}

TEST(PpoSurrogate, AtTheOldPolicyIsThePolicyGradientOfTheWeightedLogLikelihood) {
  // At theta_old every ratio is 1 and nothing is clipped: the gradient must be that of
  // sum_j w_j log pi(a_j | mu_j(theta)), here by finite differences of the Gaussian log-density
  // written out in the test.
  PpoCase c;
  const Eigen::VectorXd theta = c.policy.params();
  policy::LearnedPolicyWorkspace ws;
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(c.policy.num_params());
  Eigen::Ref<Vector> g(grad);
  int clipped = -1;
  const double loss = PpoSurrogate(c.policy, c.x, c.h, c.a, c.mu_old, c.sigma, c.w, 0.2, &ws, &g, &clipped);
  EXPECT_EQ(clipped, 0);
  EXPECT_NEAR(loss, c.w.sum(), 1e-14);
  auto weighted_log_likelihood = [&](const Eigen::VectorXd& th) {
    c.policy.set_params(th);
    const Matrix mu = c.policy.Logits(c.x, c.h, &ws);
    double s = 0.0;
    for (Eigen::Index j = 0; j < mu.cols(); ++j) s += c.w[j] * -(c.a.col(j) - mu.col(j)).squaredNorm() / (2 * c.sigma * c.sigma);
    return s;
  };
  const double h_fd = 1e-6;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[i] += h_fd;
    tm[i] -= h_fd;
    const double fd = (weighted_log_likelihood(tp) - weighted_log_likelihood(tm)) / (2 * h_fd);
    EXPECT_NEAR(grad[i], fd, 1e-6 * (1.0 + std::abs(fd))) << "parameter " << i;
  }
}

TrainOptions SmallOptions(Algorithm algorithm, int threads) {
  TrainOptions o = ShortTraining(threads);
  o.ac.algorithm = algorithm;
  o.ac.critic_hidden = {32, 32};
  return o;
}

policy::LearnedPolicyConfig SmallNet() {
  policy::LearnedPolicyConfig c;
  c.hidden = {32, 32};
  return c;
}

TEST(ActorCritic, AndPpoGiveBitwiseIdenticalParametersForOneAndTwoThreads) {
  const System sys(FourPlantScenario());
  for (Algorithm alg : {Algorithm::kActorCritic, Algorithm::kPpo}) {
    policy::LearnedPolicy a(sys.layout(), SmallNet()), b(sys.layout(), SmallNet());
    a.Initialize(1);
    b.Initialize(1);
    TrainOptions oa = SmallOptions(alg, 1), ob = SmallOptions(alg, 2);
    oa.iterations = ob.iterations = 4;
    oa.episodes = ob.episodes = 120;  // three rollout chunks, several gradient blocks
    Trainer ta(sys, a, oa), tb(sys, b, ob);
    const auto ha = ta.Run();
    const auto hb = tb.Run();
    EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size())) << ToString(alg);
    EXPECT_EQ(0, std::memcmp(ta.critic()->params().data(), tb.critic()->params().data(),
                             sizeof(double) * ta.critic()->num_params()))
        << ToString(alg);
    for (std::size_t i = 0; i < ha.size(); ++i) EXPECT_EQ(ha[i].grad_norm, hb[i].grad_norm);
  }
}

TEST(Ppo, WithOneEpochOfOneMinibatchTakesTheActorCriticStep) {
  // One epoch over one minibatch: every ratio is 1 at the only step, so PPO's update is the
  // policy-gradient (actor-critic) update on the same advantages, up to the order of the sums.
  const System sys(FourPlantScenario());
  policy::LearnedPolicy a(sys.layout(), SmallNet()), b(sys.layout(), SmallNet());
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions oa = SmallOptions(Algorithm::kActorCritic, 2), ob = SmallOptions(Algorithm::kPpo, 2);
  ob.ac.ppo_epochs = 1;
  ob.ac.ppo_minibatches = 1;
  oa.iterations = ob.iterations = 3;
  Trainer ta(sys, a, oa), tb(sys, b, ob);
  const auto ha = ta.Run();
  const auto hb = tb.Run();
  for (std::size_t i = 0; i < ha.size(); ++i) EXPECT_NEAR(ha[i].grad_norm, hb[i].grad_norm, 1e-9 * ha[i].grad_norm);
  EXPECT_LT((a.params() - b.params()).lpNorm<Eigen::Infinity>(), 1e-9);
}

TEST(ActorCriticAndPpo, LearnToBeatTheNearEqualSplitTheyStartFrom) {
  const System sys(FourPlantScenario());
  for (Algorithm alg : {Algorithm::kActorCritic, Algorithm::kPpo}) {
    policy::LearnedPolicy pol(sys.layout(), SmallNet());
    pol.Initialize(2);
    TrainOptions o = SmallOptions(alg, 2);
    o.iterations = 40;
    const PairedGain g = TrainAndMeasureGain(sys, pol, o, ToString(alg));
    EXPECT_GT(g.mean, 5.0 * g.se) << ToString(alg);
  }
}

}  // namespace
}  // namespace wcs::rl

// The combinations of PPO with the scheduling head and the average-power constraint (added when
// the branches were merged).
namespace wcs::rl {
namespace {

TEST(Ppo, IsRefusedWithFewerChannelsThanPlants) {
  ScenarioSpec spec = FourPlantScenario();
  spec.channels = 2;
  const System sys(spec);
  policy::LearnedPolicy p(sys.layout(), SmallNet());
  p.Initialize(1);
  EXPECT_THROW(Trainer(sys, p, SmallOptions(Algorithm::kPpo, 1)), InputError);
  EXPECT_NO_THROW(Trainer(sys, p, SmallOptions(Algorithm::kActorCritic, 1)));
}

TEST(Ppo, UpdatesTheDualVariableOfAnAveragePowerConstraint) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicyConfig net = SmallNet();
  net.unused_power_logit = true;
  policy::LearnedPolicy p(sys.layout(), net);
  p.Initialize(1);
  TrainOptions o = SmallOptions(Algorithm::kPpo, 2);
  o.iterations = 3;
  o.average_power = 0.3;  // far below the initial near-full spending of p_max = 1.5
  o.dual_step = 0.5;
  Trainer t(sys, p, o);
  const auto h = t.Run();
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(h[0].dual, 0.0);
  for (std::size_t k = 0; k + 1 < h.size(); ++k)
    EXPECT_DOUBLE_EQ(h[k + 1].dual, std::max(0.0, h[k].dual + 0.5 * (h[k].mean_power - 0.3))) << k;
  EXPECT_GT(h[1].dual, 0.0);
}

}  // namespace
}  // namespace wcs::rl

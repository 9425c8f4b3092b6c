// The water-filling head (policy/water_fill_head.h): its allocation against the optimality (KKT)
// conditions of the concave program it solves, computed here from the powers alone, and against
// the bisection solver; its invariances and its refusals; and the learned policy's mean and
// sampled actions with it, against the Gaussian-softmax head's on the same network and the same
// random numbers (a softmax allocation gives back the logits up to a common shift, and the
// water-filling ignores that shift).

#include "wcs/policy/water_fill_head.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "wcs/common/check.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/policy/myopic_optimal.h"
#include "policy_fixtures.h"

namespace wcs::policy {
namespace {

Matrix ExpFading(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::exponential_distribution<double> e(1.0);
  Matrix M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = e(gen);
  return M;
}

// p maximises sum_i g_i (1 - exp(-h_i p_i)) over sum p = p_max, p >= 0 (g_i = exp(a_i) > 0, h_i > 0)
// if and only if, for one level nu, g_i h_i exp(-h_i p_i) = nu where p_i > 0 and g_i h_i <= nu
// where p_i = 0. Checked with the gains scaled by exp(-max a) (the program's solution does not
// change), so that nothing overflows.
void ExpectKkt(const Vector& a, const Vector& h, const Vector& p, double p_max) {
  const Eigen::Index m = a.size();
  EXPECT_NEAR(p.sum(), p_max, 1e-12 * p_max);
  const double top = a.maxCoeff();
  double nu = -1.0;
  for (Eigen::Index i = 0; i < m; ++i) {
    EXPECT_GE(p[i], 0.0);
    if (p[i] > 1e-12) {
      const double marginal = std::exp(a[i] - top) * h[i] * std::exp(-h[i] * p[i]);
      if (nu < 0) nu = marginal;
      EXPECT_NEAR(marginal, nu, 1e-9 * nu) << "active plant " << i;
    }
  }
  ASSERT_GT(nu, 0.0) << "no plant is active";
  for (Eigen::Index i = 0; i < m; ++i)
    if (p[i] <= 1e-12) EXPECT_LE(std::exp(a[i] - top) * h[i], nu * (1 + 1e-9)) << "inactive plant " << i;
}

TEST(WaterFillHead, PowersMeetTheOptimalityConditionsAndAgreeWithBisection) {
  for (int m : {1, 2, 5, 15, 40}) {
    const int N = 64;
    const Matrix a = TestNormals(m, N, 10 + m, 2.0), h = ExpFading(m, N, 20 + m);
    const double p_max = 0.4 * m;
    Matrix p(m, N);
    WaterFillPower(a, h, p_max, p);
    for (int n = 0; n < N; ++n) {
      SCOPED_TRACE("m " + std::to_string(m) + " column " + std::to_string(n));
      ExpectKkt(a.col(n), h.col(n), p.col(n), p_max);
      // The bisection solver on the unscaled gains exp(a).
      const Vector g = a.col(n).array().exp(), hc = h.col(n);
      Vector q(m);
      MyopicOptimalPolicy::WaterFillBisection(hc.data(), g.data(), m, p_max, q.data());
      for (int i = 0; i < m; ++i) EXPECT_NEAR(p(i, n), q[i], 1e-9 * p_max) << "plant " << i;
    }
  }
}

TEST(WaterFillHead, ACommonShiftOfTheLogitsChangesNothing) {
  const int m = 10, N = 32;
  const Matrix a = TestNormals(m, N, 3, 1.5), h = ExpFading(m, N, 4);
  Matrix p(m, N), q(m, N);
  WaterFillPower(a, h, 4.0, p);
  WaterFillPower((a.array() + 300.0).matrix(), h, 4.0, q);
  EXPECT_LE((p - q).cwiseAbs().maxCoeff(), 1e-12);
  WaterFillPower((a.array() - 300.0).matrix(), h, 4.0, q);
  EXPECT_LE((p - q).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(WaterFillHead, LargeLogitsStayFiniteAndTheLargestTakesAll) {
  Matrix a(3, 2), h(3, 2), p(3, 2);
  a << 1000, -1000, 0, 900, -1000, 2000;
  h << 0.5, 1.0, 2.0, 0.3, 1.5, 0.7;
  WaterFillPower(a, h, 3.0, p);
  ASSERT_TRUE(p.allFinite());
  // exp(-1000) is 0 next to exp(0): plant 0 gets everything in column 0; plant 2 in column 1.
  EXPECT_DOUBLE_EQ(p(0, 0), 3.0);
  EXPECT_DOUBLE_EQ(p(1, 0) + p(2, 0), 0.0);
  EXPECT_DOUBLE_EQ(p(2, 1), 3.0);
}

TEST(WaterFillHead, PlantsWithoutChannelGetNothingAndNoChannelAtAllSplitsEqually) {
  Matrix a(3, 2), h(3, 2), p(3, 2);
  a << 0.1, 0.2, 0.3, -0.4, 0.5, 0.6;
  h << 0.0, -1.0, 1.0, -0.5, 2.0, 0.0;  // column 1: no plant sees a channel
  WaterFillPower(a, h, 1.5, p);
  EXPECT_EQ(p(0, 0), 0.0);
  EXPECT_NEAR(p(1, 0) + p(2, 0), 1.5, 1e-12);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(p(i, 1), 0.5);
}

TEST(WaterFillHead, NonFiniteLogitsAreRefusedNamingTheColumn) {
  Matrix a = Matrix::Zero(2, 3), h = Matrix::Ones(2, 3), p(2, 3);
  a(1, 1) = std::nan("");
  try {
    WaterFillPower(a, h, 1.0, p);
    FAIL() << "expected a NumericalError";
  } catch (const NumericalError& e) {
    EXPECT_EQ(std::string(e.what()), "water-fill: column 1 of the logits is not finite");
  }
  a(1, 1) = 0.0;
  a(0, 2) = INFINITY;
  EXPECT_THROW(WaterFillPower(a, h, 1.0, p), NumericalError);
}

SystemLayout Layout(int m, int channels = 0) {
  SystemLayout l = PlantLayout(m, 1, 2.5);
  l.channels = channels;
  return l;
}

LearnedPolicyConfig Config(Architecture arch, PolicyHead head) {
  LearnedPolicyConfig c;
  c.architecture = arch;
  c.hidden = {8, 6};
  c.embedding_dim = 2;
  c.head = head;
  return c;
}

class WaterFillPolicy : public ::testing::TestWithParam<Architecture> {};

// Mean action: WaterFillPower of the network's logits on the observed fading, bit for bit.
// Sampled action: the same network with the Gaussian-softmax head, on the same seed, episode
// and step, draws the same logits a; its allocation p_max softmax(a) gives a back up to a shift
// (ln p), and the water-fill head's sampled allocation must be WaterFillPower of that.
TEST_P(WaterFillPolicy, MeanAndSampledActionsWaterFillTheLogits) {
  const int m = 5, N = 7;
  LearnedPolicy wf(Layout(m), Config(GetParam(), PolicyHead::kWaterFill));
  LearnedPolicy soft(Layout(m), Config(GetParam(), PolicyHead::kGaussianSoftmax));
  EXPECT_TRUE(wf.water_fill());
  EXPECT_FALSE(soft.water_fill());
  wf.Initialize(11);
  const Vector theta = wf.params() + 0.4 * TestNormals(static_cast<int>(wf.num_params()), 1, 12, 1.0);
  wf.set_params(theta);
  soft.set_params(theta);
  const Matrix x = TestNormals(m, N, 13, 2.0), h = ExpFading(m, N, 14);
  LearnedPolicyWorkspace ws;
  const Matrix mu = wf.Logits(x, h, &ws);
  Matrix expected(m, N), p(m, N);
  WaterFillPower(mu, h, 2.5, expected);
  wf.Allocate(Observation(x, h, 3), p);
  EXPECT_EQ(p, expected);

  wf.set_action(ActionMode::kSample, 0.7);
  soft.set_action(ActionMode::kSample, 0.7);
  const Observation obs(x, h, 3, /*first_episode=*/20, /*seed=*/99);
  Matrix ps(m, N), pw(m, N);
  soft.Allocate(obs, ps);
  wf.Allocate(obs, pw);
  const Matrix recovered = ps.array().log().matrix();
  WaterFillPower(recovered, h, 2.5, expected);
  EXPECT_LE((pw - expected).cwiseAbs().maxCoeff(), 1e-9);
  // Sampled, not the mean: the draws moved the allocation.
  Matrix pm(m, N);
  WaterFillPower(mu, h, 2.5, pm);
  EXPECT_GT((pw - pm).cwiseAbs().maxCoeff(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Architectures, WaterFillPolicy,
                         ::testing::Values(Architecture::kCentral, Architecture::kPerPlant, Architecture::kDeepSet),
                         [](const ::testing::TestParamInfo<Architecture>& i) {
                           std::string s = ToString(i.param);
                           for (char& ch : s)
                             if (ch == '-') ch = '_';
                           return s;
                         });

TEST(WaterFillPolicyConfig, NamesParseAndTheHeadRefusesWhatItCannotDo) {
  PolicyHead h = PolicyHead::kGaussianSoftmax;
  ASSERT_TRUE(ParsePolicyHead("water-fill", &h));
  EXPECT_EQ(h, PolicyHead::kWaterFill);
  EXPECT_STREQ(ToString(PolicyHead::kWaterFill), "water-fill");

  LearnedPolicyConfig c = Config(Architecture::kCentral, PolicyHead::kWaterFill);
  c.unused_power_logit = true;
  try {
    c.Validate();
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("policy.unused_power_logit: expected false with policy.head = water-fill"),
              std::string::npos)
        << e.what();
  }
  // Fewer channels than plants: the scheduling head decides who transmits.
  try {
    LearnedPolicy p(Layout(4, 2), Config(Architecture::kCentral, PolicyHead::kWaterFill));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("policy.head: expected gaussian-softmax with channel.channels = 2 < m = 4"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("got water-fill"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wcs::policy

// The channel model options (wcs/channel/channel_model.h): Gauss-Markov fading against its
// autocorrelation rho^(2k) and its Exp(lambda) marginal (KS), and against the recursion
// recomputed from the raw innovation streams; shadowing and path loss against their laws; the
// SINR-threshold law against exp(-lambda gamma (sigma2 + I) / p) with and without interference;
// the expression law against the exponential and SINR laws written as expressions (the same
// outcomes) and a constant probability; the layout gains against the distances recomputed from
// the positions. Statistical tolerances are four standard errors.

#include "wcs/channel/channel_model.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "wcs/channel/channel.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::channel {
namespace {

constexpr double kSigmas = 4.0;

ChannelModel GaussMarkov(std::vector<double> rho) {
  ChannelModel c;
  c.fading = FadingModel::kGaussMarkov;
  c.correlation = std::move(rho);
  return c;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Gauss-Markov fading

class GaussMarkovCorrelation : public ::testing::TestWithParam<double> {};

// 100 independent chains (episodes) of 10^4 steps: 10^6 values of h. The lag-k autocorrelation
// estimate of each chain, with the known mean 1/lambda and variance 1/lambda^2, is unbiased;
// the chains are independent, so the standard error of their mean is the spread between chains
// over sqrt(100), whatever the correlation within a chain (for rho = 0.99 the integrated
// autocorrelation time of h is (1 + rho^2) / (1 - rho^2) = 100 steps).
TEST_P(GaussMarkovCorrelation, LagOneAndFiveAutocorrelationsAreRhoToTheTwoK) {
  const double rho = GetParam(), lambda = 2.0;
  constexpr int kChains = 100, kSteps = 10000;
  const Channel c({lambda}, 0.0, 0.0, GaussMarkov({rho}), 1.0);
  Keys keys(kChains);
  keys.Reset(77, 0, kChains);
  c.StartEpisodes(keys, kChains);
  Matrix h(1, kChains);
  const double mu = 1.0 / lambda, var = 1.0 / (lambda * lambda);
  std::vector<std::vector<double>> past(kChains, std::vector<double>(6, 0.0));  // ring of the last 6
  std::vector<double> s1(kChains, 0.0), s5(kChains, 0.0);
  for (int t = 0; t < kSteps; ++t) {
    c.DrawFading(keys, t, kChains, h);
    for (int e = 0; e < kChains; ++e) {
      const double d = h(0, e) - mu;
      auto& r = past[e];
      if (t >= 1) s1[e] += d * r[(t - 1) % 6];
      if (t >= 5) s5[e] += d * r[(t - 5) % 6];
      r[t % 6] = d;
    }
  }
  for (int k : {1, 5}) {
    const auto& s = k == 1 ? s1 : s5;
    double mean = 0, sq = 0;
    for (int e = 0; e < kChains; ++e) {
      const double r = s[e] / (kSteps - k) / var;
      mean += r;
      sq += r * r;
    }
    mean /= kChains;
    const double sd = std::sqrt(std::max(0.0, sq / kChains - mean * mean) * kChains / (kChains - 1));
    const double se = sd / std::sqrt(double{kChains});
    EXPECT_NEAR(mean, std::pow(rho, 2 * k), kSigmas * se) << "rho " << rho << ", lag " << k << ", se " << se;
  }
}

INSTANTIATE_TEST_SUITE_P(Rho, GaussMarkovCorrelation, ::testing::Values(0.0, 0.5, 0.9, 0.99));

// Kolmogorov-Smirnov distance of a sample from the CDF F.
double KsDistance(std::vector<double> x, const std::function<double(double)>& F) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = F(x[i]);
    d = std::max({d, f - i / n, (i + 1) / n - f});
  }
  return d;
}

// Independent samples: one value per episode at a fixed step. 1.63 / sqrt(n) is the 1% point of
// the KS distance.
TEST(GaussMarkov, MarginalIsExponentialAtEveryStep) {
  const double lambda = 1.5;
  constexpr int kN = 20000;
  const Channel c({lambda, lambda}, 0.0, 0.0, GaussMarkov({0.9, 0.5}), 1.0);
  Keys keys(kN);
  keys.Reset(5, 0, kN);
  c.StartEpisodes(keys, kN);
  Matrix h(2, kN);
  for (int t = 0; t <= 25; ++t) {
    c.DrawFading(keys, t, kN, h);
    if (t != 0 && t != 25) continue;
    for (int i = 0; i < 2; ++i) {
      std::vector<double> x;
      for (int e = 0; e < kN; ++e) x.push_back(h(i, e));
      const double d = KsDistance(x, [&](double v) { return 1.0 - std::exp(-lambda * v); });
      EXPECT_LT(d, 1.63 / std::sqrt(double{kN})) << "step " << t << ", plant " << i;
    }
  }
}

// The recursion recomputed from the raw innovation streams: g_0 = e_0, g_t = rho g_t-1 +
// sqrt(1 - rho^2) e_t, e_t = (Z_2i + i Z_2i+1) / sqrt(2), h = |g|^2 / lambda.
TEST(GaussMarkov, IsTheRecursionOverTheInnovationStreams) {
  const std::vector<double> rho = {0.3, 0.95}, rate = {1.0, 0.25};
  constexpr int kN = 5;
  constexpr std::uint64_t kSeed = 3, kFirst = 10;
  const Channel c(rate, 0.0, 0.0, GaussMarkov(rho), 1.0);
  Keys keys(kN);
  keys.Reset(kSeed, kFirst, kN);
  c.StartEpisodes(keys, kN);
  Matrix h(2, kN);
  std::vector<double> gr(2 * kN), gi(2 * kN);
  for (int t = 0; t < 12; ++t) {
    c.DrawFading(keys, t, kN, h);
    for (int e = 0; e < kN; ++e) {
      random::RandomStream s(kSeed, random::Purpose::kFadingInnovation, kFirst + e, t);
      for (int i = 0; i < 2; ++i) {
        const double zr = s.Normal(), zi = s.Normal();
        const double er = std::sqrt(0.5) * zr, ei = std::sqrt(0.5) * zi;
        double& a = gr[2 * e + i];
        double& b = gi[2 * e + i];
        const double sd = std::sqrt(1.0 - rho[i] * rho[i]);
        a = t == 0 ? er : rho[i] * a + sd * er;
        b = t == 0 ? ei : rho[i] * b + sd * ei;
        EXPECT_NEAR(h(i, e), (a * a + b * b) / rate[i], 1e-12 * (1 + h(i, e))) << t << " " << e << " " << i;
      }
    }
  }
}

TEST(GaussMarkov, StepsMustBeDrawnInOrder) {
  const Channel c({1.0}, 0.0, 0.0, GaussMarkov({0.5}), 1.0);
  Keys keys(2);
  keys.Reset(1, 0, 2);
  c.StartEpisodes(keys, 2);
  Matrix h(1, 2);
  c.DrawFading(keys, 0, 2, h);
  EXPECT_THROW(c.DrawFading(keys, 2, 2, h), std::logic_error);
}

TEST(ChannelModel, RejectsOutOfRangeOptionsNamingTheKey) {
  EXPECT_NE(ErrorOf([] { Channel({1.0}, 0, 0, GaussMarkov({1.0}), 1.0); }).find("channel.fading.correlation"),
            std::string::npos);
  ChannelModel c;
  c.shadowing_db = -1;
  EXPECT_NE(ErrorOf([&] { Channel({1.0}, 0, 0, c, 1.0); }).find("channel.fading.shadowing_db"), std::string::npos);
  c = ChannelModel();
  c.interference = Matrix::Zero(2, 2);
  c.interference(0, 1) = 0.5;
  EXPECT_NE(ErrorOf([&] { Channel({1.0, 1.0}, 0, 0, c, 1.0); }).find("channel.interference"), std::string::npos);
  c.success = SuccessModel::kSinrThreshold;
  c.interference(1, 1) = 0.1;
  EXPECT_NE(ErrorOf([&] { Channel({1.0, 1.0}, 0, 0, c, 1.0); }).find("zero diagonal"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Shadowing and path loss

TEST(Shadowing, GainsAreLogNormalInDecibelsAndConstantOverAnEpisode) {
  const double sigma_db = 6.0;
  constexpr int kN = 20000;
  ChannelModel c;
  c.shadowing_db = sigma_db;
  const Channel ch({1.0}, 0.0, 0.0, c, 1.0);
  Keys keys(kN);
  keys.Reset(8, 0, kN);
  ch.StartEpisodes(keys, kN);
  std::vector<double> z;
  for (int e = 0; e < kN; ++e) {
    const double s = keys.scale(0, e);
    EXPECT_EQ(s, std::exp(sigma_db * std::log(10.0) / 10.0 *
                          random::RandomStream(8, random::Purpose::kShadowing, e, 0).Normal()));
    z.push_back(10.0 * std::log10(s) / sigma_db);
  }
  EXPECT_LT(KsDistance(z, [](double v) { return 0.5 * std::erfc(-v / std::sqrt(2.0)); }), 1.63 / std::sqrt(double{kN}));
  // h = s f: E[h] = E[s] / lambda = exp((sigma ln 10 / 10)^2 / 2). The steps of an episode share
  // s, so the standard error is that of the episodes' means over their 3 steps (independent).
  Matrix h(1, kN);
  std::vector<double> per(kN, 0.0);
  for (int t = 0; t < 3; ++t) {
    ch.DrawFading(keys, t, kN, h);
    for (int e = 0; e < kN; ++e) {
      const double f = random::RandomStream(8, random::Purpose::kFading, e, t).Exponential();
      EXPECT_DOUBLE_EQ(h(0, e), keys.scale(0, e) * f);
      per[e] += h(0, e) / 3.0;
    }
  }
  double sum = 0, sq = 0;
  for (double v : per) {
    sum += v;
    sq += v * v;
  }
  const double mean = sum / kN, se = std::sqrt((sq / kN - mean * mean) / (kN - 1));
  const double k = sigma_db * std::log(10.0) / 10.0;
  EXPECT_NEAR(mean, std::exp(0.5 * k * k), kSigmas * se);
}

TEST(PathLoss, MeanFadingIsTheGainOverTheRate) {
  ChannelModel c;
  c.distance = {0.5, 2.0, 4.0};
  c.path_loss_exponent = 3.0;
  EXPECT_EQ(c.PathGains(3), (std::vector<double>{1.0, 1.0 / 8, 1.0 / 64}));
  const Channel ch({1.0, 1.0, 2.0}, 0.0, 0.0, c, 1.0);
  constexpr int kN = 100000;
  Keys keys(kN);
  keys.Reset(4, 0, kN);
  ch.StartEpisodes(keys, kN);
  Matrix h(3, kN);
  ch.DrawFading(keys, 0, kN, h);
  const double want[] = {1.0, 1.0 / 8, 1.0 / 128};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(h.row(i).mean(), want[i], kSigmas * want[i] / std::sqrt(double{kN})) << i;
}

// ---------------------------------------------------------------------------------------------
// Success laws and interference

// Frequency of success over n episodes x steps of the channel at fixed powers p.
Vector Frequencies(const Channel& ch, const Vector& p, int n, int steps, Matrix* joint = nullptr) {
  const int m = ch.m();
  Keys keys(n);
  keys.Reset(12, 0, n);
  ch.StartEpisodes(keys, n);
  Matrix h(m, n), e1(m, n), ok(m, n), P = p.replicate(1, n);
  Vector sum = Vector::Zero(m);
  double both = 0;
  for (int t = 0; t < steps; ++t) {
    ch.DrawFading(keys, t, n, h);
    ch.DrawPacketExponentials(keys, t, n, e1);
    ch.Outcomes(keys, h, P, e1, ok);
    sum += ok.rowwise().sum();
    if (m == 2) both += (ok.row(0).array() * ok.row(1).array()).sum();
  }
  if (joint) *joint = Matrix::Constant(1, 1, both / (static_cast<double>(n) * steps));
  return sum / (static_cast<double>(n) * steps);
}

struct SinrCase {
  double gamma, sigma2, p, lambda;
};

class SinrThreshold : public ::testing::TestWithParam<SinrCase> {};

TEST_P(SinrThreshold, SuccessFrequencyIsExpOfMinusLambdaGammaNoiseOverPower) {
  const SinrCase k = GetParam();
  ChannelModel c;
  c.success = SuccessModel::kSinrThreshold;
  c.threshold = k.gamma;
  c.noise = k.sigma2;
  const Channel ch({k.lambda}, 0.0, 0.0, c, 4.0);
  constexpr int kN = 20000, kSteps = 10;
  const double f = Frequencies(ch, Vector::Constant(1, k.p), kN, kSteps)[0];
  const double want = std::exp(-k.lambda * k.gamma * k.sigma2 / k.p);
  EXPECT_NEAR(f, want, kSigmas * std::sqrt(want * (1 - want) / (double{kN} * kSteps)));
}

INSTANTIATE_TEST_SUITE_P(Cases, SinrThreshold,
                         ::testing::Values(SinrCase{1, 1, 1, 1}, SinrCase{2, 0.5, 1.5, 1}, SinrCase{0.5, 2, 0.8, 2},
                                           SinrCase{4, 0.1, 2, 0.5}, SinrCase{1, 0.2, 3, 1.5}));

// Two links, fixed gains: I_1 = G_12 p_2, I_2 = G_21 p_1, and the links' fading independent:
// P_i = exp(-lambda_i gamma (sigma2 + I_i) / p_i), P(both) = P_1 P_2.
TEST(Interference, TwoLinkSuccessFrequenciesMatchTheClosedForm) {
  ChannelModel c;
  c.success = SuccessModel::kSinrThreshold;
  c.threshold = 1.0;
  c.noise = 0.3;
  c.interference = Matrix{{0.0, 0.5}, {0.8, 0.0}};
  const Channel ch({1.0, 2.0}, 0.0, 0.0, c, 2.0);
  const Vector p{{1.2, 0.7}};
  constexpr int kN = 20000, kSteps = 10;
  Matrix joint;
  const Vector f = Frequencies(ch, p, kN, kSteps, &joint);
  const double p1 = std::exp(-1.0 * 1.0 * (0.3 + 0.5 * 0.7) / 1.2), p2 = std::exp(-2.0 * 1.0 * (0.3 + 0.8 * 1.2) / 0.7);
  const double n = double{kN} * kSteps;
  EXPECT_NEAR(f[0], p1, kSigmas * std::sqrt(p1 * (1 - p1) / n));
  EXPECT_NEAR(f[1], p2, kSigmas * std::sqrt(p2 * (1 - p2) / n));
  EXPECT_NEAR(joint(0, 0), p1 * p2, kSigmas * std::sqrt(p1 * p2 * (1 - p1 * p2) / n));
}

TEST(Interference, IsTheGainsTimesTheOtherPlantsPowers) {
  const Matrix G{{0, 1, 2}, {3, 0, 4}, {5, 6, 0}};
  const Matrix p{{1, 0.5}, {2, 0.25}, {3, 1}};
  Matrix I(3, 2);
  Interference(G, p, I);
  EXPECT_EQ(I, (Matrix{{1 * 2 + 2 * 3, 1 * 0.25 + 2 * 1}, {3 * 1 + 4 * 3, 3 * 0.5 + 4 * 1}, {5 * 1 + 6 * 2, 5 * 0.5 + 6 * 0.25}}));
  // A channel assignment restricts it: plants 1 and 3 on one channel, 2 on another.
  Matrix Gc = G;
  Gc(0, 1) = Gc(1, 0) = Gc(1, 2) = Gc(2, 1) = 0;
  Interference(Gc, p, I);
  EXPECT_EQ(I.col(0), (Vector{{6, 0, 5}}));
}

// The expression law with q = 1 - exp(-h p) is the exponential law draw for draw, and with
// q = (h p >= gamma (sigma2 + interference)) the SINR law; a constant q is a coin of that bias.
TEST(ExpressionLaw, ReproducesTheExponentialAndSinrLawsOutcomeForOutcome) {
  constexpr int kN = 2000, kSteps = 5;
  ChannelModel e;
  e.success = SuccessModel::kExpression;
  e.expression = "1 - exp(-h*p)";
  ChannelModel sinr;
  sinr.success = SuccessModel::kSinrThreshold;
  sinr.threshold = 2.0;
  sinr.noise = 0.5;
  sinr.interference = Matrix{{0.0, 0.4}, {0.3, 0.0}};
  ChannelModel es = sinr;
  es.success = SuccessModel::kExpression;
  es.expression = "h*p >= 2*(0.5 + interference) && h*p > 0";
  const Channel paper({1.0, 0.5}, 0, 0), ce({1.0, 0.5}, 0, 0, e, 2.0), cs({1.0, 0.5}, 0, 0, sinr, 2.0),
      ces({1.0, 0.5}, 0, 0, es, 2.0);
  Keys k1(kN), k2(kN), k3(kN), k4(kN);
  for (auto* k : {&k1, &k2, &k3, &k4}) k->Reset(21, 0, kN);
  ce.StartEpisodes(k2, kN);
  cs.StartEpisodes(k3, kN);
  ces.StartEpisodes(k4, kN);
  Matrix h(2, kN), e1(2, kN), a(2, kN), b(2, kN), p(2, kN);
  for (int t = 0; t < kSteps; ++t) {
    paper.DrawFading(k1, t, kN, h);
    paper.DrawPacketExponentials(k1, t, kN, e1);
    for (int j = 0; j < kN; ++j) p.col(j) << 2.0 * j / kN, 2.0 * (kN - j) / kN;
    Channel::PacketOutcomes(h, p, e1, a);
    ce.Outcomes(k2, h, p, e1, b);
    EXPECT_EQ(a, b) << "step " << t;
    cs.Outcomes(k3, h, p, e1, a);
    ces.Outcomes(k4, h, p, e1, b);
    EXPECT_EQ(a, b) << "step " << t;
  }
  ChannelModel coin;
  coin.success = SuccessModel::kExpression;
  coin.expression = "0.3";
  const double f = Frequencies(Channel({1.0}, 0, 0, coin, 1.0), Vector::Constant(1, 0.5), 20000, 10)[0];
  EXPECT_NEAR(f, 0.3, kSigmas * std::sqrt(0.3 * 0.7 / 200000));
}

TEST(ExpressionLaw, RejectsBadExpressionsNamingTheKey) {
  for (const char* bad : {"2*h", "x + 1", "1 +", "", "h, p", "-0.1 + 0*h"}) {
    const std::string msg = ErrorOf([&] { SuccessExpression(bad, 1.0); });
    EXPECT_EQ(msg.rfind("channel.success.expression: ", 0), 0u) << bad << ": " << msg;
  }
  EXPECT_NE(ErrorOf([] { SuccessExpression("2*h", 1.0); }).find("expected a probability in [0, 1]"), std::string::npos);
  EXPECT_NE(ErrorOf([] { SuccessExpression("x + 1", 1.0); }).find("unknown name 'x'"), std::string::npos);
  const SuccessExpression q("min(1, h*p*100)", 1.0);  // passes the grid check ...
  EXPECT_EQ(q(1, 1, 0), 1.0);
  const SuccessExpression r("h < 30 ? 0.5 : 2", 1.0);  // ... a value outside [0, 1] later is numerical
  EXPECT_THROW(r(40, 1, 0), NumericalError);
}

// ---------------------------------------------------------------------------------------------
// Layouts

TEST(Layout, GainsArePathLossOfTheTransmitterToReceiverDistances) {
  const std::vector<double> d = {1.0, 2.0, 0.5, 3.0};
  const Layout l = MakeLayout(4, 10.0, 7, d);
  const Eigen::MatrixXd G = LayoutGains(l, 3.0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(std::hypot(l.rx(i, 0) - l.tx(i, 0), l.rx(i, 1) - l.tx(i, 1)), d[i], 1e-12);
    EXPECT_GE(l.tx(i, 0), 0.0);
    EXPECT_LE(l.tx(i, 1), 10.0);
    for (int j = 0; j < 4; ++j) {
      const double dist = std::hypot(l.tx(j, 0) - l.rx(i, 0), l.tx(j, 1) - l.rx(i, 1));
      EXPECT_DOUBLE_EQ(G(i, j), i == j ? 0.0 : std::pow(std::max(dist, 1.0), -3.0)) << i << " " << j;
    }
  }
  EXPECT_EQ(LayoutGains(MakeLayout(4, 10.0, 7, d), 3.0), G);  // a function of the seed
  EXPECT_NE(LayoutGains(MakeLayout(4, 10.0, 8, d), 3.0), G);
}

}  // namespace
}  // namespace wcs::channel

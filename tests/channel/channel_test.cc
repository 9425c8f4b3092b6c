// The channel laws: packet success q(h, p) = 1 - exp(-h p) and its mean over Exp(lambda) fading,
// p / (lambda + p), checked by Monte Carlo with the library's own random streams; the validation
// of Channel; and its batched draws, against the raw RandomStream draws of their purposes (the
// same numbers) and against the laws' moments (mean fading 1 / lambda, noise variances, success
// frequency) within four standard errors.

#include "wcs/channel/channel.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::channel {
namespace {

// Four standard errors: a correct implementation fails one such check in ~16000, while a wrong
// law (e.g. exp(-h p) instead of 1 - exp(-h p), or a mean 1/lambda mistaken for the rate) is off
// by hundreds of standard errors at 10^6 draws.
constexpr double kSigmas = 4.0;

struct SuccessCase {
  double lambda, p;
};

void PrintTo(const SuccessCase& c, std::ostream* os) { *os << "lambda " << c.lambda << ", p " << c.p; }

class PacketSuccess : public ::testing::TestWithParam<SuccessCase> {};

TEST_P(PacketSuccess, FrequencyOverExponentialFadingMatchesClosedForm) {
  const auto [lambda, p] = GetParam();
  constexpr int kDraws = 1000000;
  random::RandomStream fading(2024, random::Purpose::kTest, 1, 0);
  random::RandomStream packet(2024, random::Purpose::kTest, 2, 0);
  long successes = 0;
  for (int k = 0; k < kDraws; ++k) {
    const double h = fading.Exponential(lambda);
    if (PacketArrives(h, p, packet.Exponential())) ++successes;
  }
  const double freq = static_cast<double>(successes) / kDraws;
  const double expected = p / (lambda + p);  // E[1 - e^{-hp}] = 1 - lambda / (lambda + p)
  const double se = std::sqrt(expected * (1 - expected) / kDraws);
  EXPECT_NEAR(freq, expected, kSigmas * se);
  EXPECT_DOUBLE_EQ(MeanSuccessProbability(lambda, p), expected);
  std::printf("[ measure  ] lambda %.2f p %.2f: frequency %.5f expected %.5f (%.2f SE)\n", lambda, p, freq, expected,
              (freq - expected) / se);
}

INSTANTIATE_TEST_SUITE_P(Cases, PacketSuccess,
                         ::testing::Values(SuccessCase{1.0, 0.3}, SuccessCase{1.0, 3.0}, SuccessCase{2.0, 0.5},
                                           SuccessCase{0.5, 6.0}));

TEST(PacketArrives, FrequencyAtFixedFadingMatchesSuccessProbability) {
  // The simulator's packet draw (e1 < h p with e1 ~ Exp(1)) against the closed form 1 - e^{-hp}.
  constexpr int kDraws = 1000000;
  for (const auto& [h, p] : {std::pair{0.05, 0.3}, std::pair{1.0, 0.7}, std::pair{2.5, 1.5}}) {
    random::RandomStream packet(77, random::Purpose::kTest, 3, 0);
    long successes = 0;
    for (int k = 0; k < kDraws; ++k) successes += PacketArrives(h, p, packet.Exponential());
    const double q = SuccessProbability(h, p);
    EXPECT_NEAR(static_cast<double>(successes) / kDraws, q, kSigmas * std::sqrt(q * (1 - q) / kDraws)) << h << " " << p;
  }
  EXPECT_FALSE(PacketArrives(0.0, 3.0, 1e-300));
  EXPECT_FALSE(PacketArrives(-0.3, 2.0, 1e-300));  // a negative (noisy) fading never delivers
  EXPECT_FALSE(PacketArrives(1.0, 0.0, 1e-300));
  EXPECT_FALSE(PacketArrives(std::nan(""), 1.0, 1e-300));
  // Monotone in the power for a fixed draw: the coupling of common random numbers.
  EXPECT_TRUE(PacketArrives(1.0, 0.6, 0.5));
  EXPECT_FALSE(PacketArrives(1.0, 0.4, 0.5));
}

TEST(SuccessProbability, MatchesOneMinusExponentialAndIsAccurateForTinyProducts) {
  // Moderate products: the plain formula is accurate to ~1e-16 there.
  for (double h : {0.1, 0.7, 1.0, 2.5})
    for (double p : {0.2, 1.0, 3.0}) EXPECT_NEAR(SuccessProbability(h, p), 1.0 - std::exp(-h * p), 1e-15);
  // Tiny product: q = hp - (hp)^2 / 2 + ..., to full relative precision (1 - exp would give 0).
  const double hp = 1e-20;
  EXPECT_NEAR(SuccessProbability(1e-10, 1e-10) / hp, 1.0, 1e-15);
  EXPECT_EQ(SuccessProbability(50.0, 100.0), 1.0);
  EXPECT_EQ(SuccessProbability(0.0, 3.0), 0.0);
  EXPECT_EQ(SuccessProbability(1.0, 0.0), 0.0);
  EXPECT_EQ(SuccessProbability(-0.3, 2.0), 0.0);  // a negative (noisy) fading gives no success
}

Channel ValidChannel() { return Channel({1.0, 2.0}, 0.4, 0.4); }

TEST(Channel, ValidDescriptionIsKept) {
  const Channel c = ValidChannel();
  EXPECT_EQ(c.m(), 2);
  EXPECT_EQ(c.fading_rate()[0], 1.0);
  EXPECT_EQ(c.fading_rate()[1], 2.0);
  EXPECT_EQ(c.observation_state_variance(), 0.4);
  EXPECT_EQ(c.observation_fading_variance(), 0.4);
  EXPECT_EQ(c.state_noise_sd(), std::sqrt(0.4));
  EXPECT_EQ(c.fading_noise_sd(), std::sqrt(0.4));
}

TEST(Channel, RejectsNegativeOrNonFiniteVariances) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Channel({1.0}, -0.1, 0.0), wcs::InputError);
  EXPECT_THROW(Channel({1.0}, 0.0, -1e-9), wcs::InputError);
  EXPECT_THROW(Channel({1.0}, nan, 0.0), wcs::InputError);
  EXPECT_THROW(Channel({1.0}, 0.0, inf), wcs::InputError);
  EXPECT_NO_THROW(Channel({1.0}, 0.0, 0.0));  // zero is allowed: the clean experiment
}

TEST(Channel, RejectsBadFadingRates) {
  EXPECT_THROW(Channel({}, 0.0, 0.0), wcs::InputError);
  EXPECT_THROW(Channel({1.0, 0.0}, 0.0, 0.0), wcs::InputError);
  EXPECT_THROW(Channel({-1.0}, 0.0, 0.0), wcs::InputError);
  EXPECT_THROW(Channel({std::numeric_limits<double>::infinity()}, 0.0, 0.0), wcs::InputError);
}

TEST(Channel, ErrorNamesTheField) {
  try {
    Channel({1.0}, 0.0, -2.0);
    FAIL() << "expected wcs::InputError";
  } catch (const wcs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fading_variance"), std::string::npos) << e.what();
  }
}

TEST(Keys, AreTheEpisodeKeysOfTheFourChannelPurposes) {
  Keys keys(5);
  keys.Reset(11, 100, 3);
  for (int e = 0; e < 3; ++e) {
    EXPECT_EQ(keys.fading[e].value, random::EpisodeKey(11, random::Purpose::kFading, 100 + e).value);
    EXPECT_EQ(keys.observe_state[e].value, random::EpisodeKey(11, random::Purpose::kObserveState, 100 + e).value);
    EXPECT_EQ(keys.observe_fading[e].value, random::EpisodeKey(11, random::Purpose::kObserveFading, 100 + e).value);
    EXPECT_EQ(keys.packet[e].value, random::EpisodeKey(11, random::Purpose::kPacket, 100 + e).value);
  }
  EXPECT_THROW(keys.Reset(11, 0, 6), std::logic_error);
}

// The batched draws are the raw stream draws of their purpose: episode e (global first + e) at
// step t draws RandomStream(seed, purpose, first + e, t), entries in row order.
constexpr std::uint64_t kSeed = 9, kFirst = 40, kStep = 7;
constexpr int kEpisodes = 13;  // odd, not a multiple of the 8 lanes

TEST(DrawFading, IsTheFadingStreamsExponentialsOverTheRate) {
  const Channel c({1.0, 0.5, 4.0}, 0.0, 0.0);
  Keys keys(16);
  keys.Reset(kSeed, kFirst, kEpisodes);
  Matrix big = Matrix::Constant(5, 16, -7.0);  // a block with an outer stride of 5
  c.DrawFading(keys, kStep, kEpisodes, big.middleRows(1, 3));
  for (int e = 0; e < kEpisodes; ++e) {
    random::RandomStream s(kSeed, random::Purpose::kFading, kFirst + e, kStep);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(big(1 + i, e), s.Exponential() / c.fading_rate()[i]) << i << " " << e;
    EXPECT_EQ(big(0, e), -7.0);
    EXPECT_EQ(big(4, e), -7.0);
  }
  for (int e = kEpisodes; e < 16; ++e) EXPECT_EQ(big(1, e), -7.0);  // columns beyond n untouched
}

TEST(DrawFading, MeanPerPlantIsOneOverTheRate) {
  const std::vector<double> rates = {1.0, 0.5, 4.0};
  const Channel c(rates, 0.0, 0.0);
  constexpr int kN = 20000, kSteps = 10;
  Keys keys(kN);
  keys.Reset(2024, 0, kN);
  Matrix h(3, kN);
  Vector sum = Vector::Zero(3);
  for (int t = 0; t < kSteps; ++t) {
    c.DrawFading(keys, t, kN, h);
    sum += h.rowwise().sum();
  }
  for (int i = 0; i < 3; ++i) {
    const double mean = 1.0 / rates[i], se = mean / std::sqrt(double{kN} * kSteps);  // Exp: sd = mean
    EXPECT_NEAR(sum[i] / (double{kN} * kSteps), mean, kSigmas * se) << "plant " << i;
  }
}

TEST(ObserveFading, AddsTheObserveFadingStreamsNormalsScaledBySd) {
  const Channel c({1.0, 2.0}, 0.0, 0.25);
  Keys keys(kEpisodes);
  keys.Reset(kSeed, kFirst, kEpisodes);
  Matrix h(2, kEpisodes), h_obs(2, kEpisodes);
  c.DrawFading(keys, kStep, kEpisodes, h);
  c.ObserveFading(keys, kStep, h, h_obs);
  for (int e = 0; e < kEpisodes; ++e) {
    random::RandomStream s(kSeed, random::Purpose::kObserveFading, kFirst + e, kStep);
    for (int i = 0; i < 2; ++i) EXPECT_EQ(h_obs(i, e), h(i, e) + 0.5 * s.Normal());
  }
  // The same numbers into blocks with an outer stride (column by column, not one flat loop).
  Matrix big_h = Matrix::Zero(4, kEpisodes), big_obs = Matrix::Zero(4, kEpisodes);
  big_h.middleRows(1, 2) = h;
  c.ObserveFading(keys, kStep, big_h.middleRows(1, 2), big_obs.middleRows(2, 2));
  EXPECT_EQ(Matrix(big_obs.middleRows(2, 2)), h_obs);
  // Without noise the observation is the fading itself.
  const Channel clean({1.0, 2.0}, 0.4, 0.0);
  c.ObserveFading(keys, kStep, h, h_obs);
  clean.ObserveFading(keys, kStep, h, h_obs);
  EXPECT_EQ(h_obs, h);
}

TEST(ObserveFading, NoiseHasTheGivenVarianceAndCanMakeTheObservationNegative) {
  constexpr double kVar = 0.4;
  const Channel c({1.0}, 0.0, kVar);
  constexpr int kN = 200000;
  Keys keys(kN);
  keys.Reset(5, 0, kN);
  Matrix h(1, kN), h_obs(1, kN);
  c.DrawFading(keys, 3, kN, h);
  c.ObserveFading(keys, 3, h, h_obs);
  const Vector v = (h_obs - h).row(0).transpose();
  const double mean = v.mean(), var = (v.array() - mean).square().sum() / (kN - 1);
  EXPECT_NEAR(mean, 0.0, kSigmas * std::sqrt(kVar / kN));
  EXPECT_NEAR(var, kVar, kSigmas * kVar * std::sqrt(2.0 / (kN - 1)));  // sd of a normal sample variance
  EXPECT_LT(h_obs.minCoeff(), 0.0);  // passed on as is, not clamped
}

TEST(ObserveStates, AddsTheObserveStateStreamsNormalsScaledBySd) {
  const Channel c({1.0}, 0.09, 0.0);
  constexpr int kNx = 5;
  Keys keys(kEpisodes);
  keys.Reset(kSeed, kFirst, kEpisodes);
  Matrix x = Matrix::Random(kNx, kEpisodes), noise(kNx, kEpisodes), x_obs(kNx, kEpisodes);
  c.DrawStateNoise(keys, kStep, kEpisodes, noise);
  c.ObserveStates(x, noise, x_obs);
  for (int e = 0; e < kEpisodes; ++e) {
    random::RandomStream s(kSeed, random::Purpose::kObserveState, kFirst + e, kStep);
    for (int j = 0; j < kNx; ++j) {
      const double z = s.Normal();
      EXPECT_EQ(noise(j, e), z);
      EXPECT_EQ(x_obs(j, e), x(j, e) + 0.3 * z);
    }
  }
  Matrix big_obs = Matrix::Zero(kNx + 3, kEpisodes);  // an output with an outer stride
  c.ObserveStates(x, noise, big_obs.topRows(kNx));
  EXPECT_EQ(Matrix(big_obs.topRows(kNx)), x_obs);
  // Without noise nothing is drawn and the observation is the state.
  const Channel clean({1.0}, 0.0, 0.4);
  Matrix untouched = Matrix::Constant(kNx, kEpisodes, 3.0);
  clean.DrawStateNoise(keys, kStep, kEpisodes, untouched);
  EXPECT_EQ(untouched, Matrix::Constant(kNx, kEpisodes, 3.0));
  clean.ObserveStates(x, untouched, x_obs);
  EXPECT_EQ(x_obs, x);
}

TEST(ObserveStates, NoiseHasTheGivenVariance) {
  constexpr double kVar = 2.5;
  const Channel c({1.0}, kVar, 0.0);
  constexpr int kN = 50000, kNx = 4;
  Keys keys(kN);
  keys.Reset(6, 0, kN);
  Matrix x = Matrix::Constant(kNx, kN, 1.5), noise(kNx, kN), x_obs(kNx, kN);
  c.DrawStateNoise(keys, 0, kN, noise);
  c.ObserveStates(x, noise, x_obs);
  const Eigen::ArrayXd v = (x_obs - x).reshaped().array();
  const double count = static_cast<double>(v.size()), mean = v.mean();
  const double var = (v - mean).square().sum() / (count - 1);
  EXPECT_NEAR(mean, 0.0, kSigmas * std::sqrt(kVar / count));
  EXPECT_NEAR(var, kVar, kSigmas * kVar * std::sqrt(2.0 / (count - 1)));
}

TEST(DrawPacketExponentials, IsThePacketStreamsExponentials) {
  const Channel c({1.0, 1.0, 3.0}, 0.0, 0.0);
  Keys keys(kEpisodes);
  keys.Reset(kSeed, kFirst, kEpisodes);
  Matrix e1(3, kEpisodes);
  c.DrawPacketExponentials(keys, kStep, kEpisodes, e1);
  for (int e = 0; e < kEpisodes; ++e) {
    random::RandomStream s(kSeed, random::Purpose::kPacket, kFirst + e, kStep);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(e1(i, e), s.Exponential());
  }
}

TEST(PacketOutcomes, FrequencyAtFixedFadingAndPowerMatchesSuccessProbability) {
  // Per plant a fixed (h, p); over the batch's packet draws the frequency is 1 - exp(-h p).
  const Matrix::Index m = 3;
  const Channel c({1.0, 1.0, 1.0}, 0.0, 0.0);
  constexpr int kN = 200000;
  Keys keys(kN);
  keys.Reset(31, 0, kN);
  Matrix e1(m, kN), success(m, kN);
  c.DrawPacketExponentials(keys, 0, kN, e1);
  const Vector hv = (Vector(m) << 0.05, 1.0, 2.5).finished(), pv = (Vector(m) << 0.3, 0.7, 1.5).finished();
  const Matrix h = hv.replicate(1, kN), p = pv.replicate(1, kN);
  Channel::PacketOutcomes(h, p, e1, success);
  for (int i = 0; i < m; ++i) {
    const double q = 1.0 - std::exp(-hv[i] * pv[i]), freq = success.row(i).mean();
    EXPECT_NEAR(freq, q, kSigmas * std::sqrt(q * (1 - q) / kN)) << "plant " << i;
  }
  EXPECT_TRUE(((success.array() == 0.0) || (success.array() == 1.0)).all());
}

TEST(PacketOutcomes, MorePowerNeverLosesAPacketThatLessPowerDelivered) {
  const Channel c({1.0, 0.5}, 0.0, 0.0);
  constexpr int kN = 5000;
  Keys keys(kN);
  keys.Reset(8, 0, kN);
  Matrix h(2, kN), e1(2, kN), low(2, kN), high(2, kN);
  c.DrawFading(keys, 4, kN, h);
  c.DrawPacketExponentials(keys, 4, kN, e1);
  random::RandomStream power(8, random::Purpose::kTest, 0, 0);
  Matrix p_low(2, kN), p_high(2, kN);
  for (int e = 0; e < kN; ++e)
    for (int i = 0; i < 2; ++i) {
      p_low(i, e) = power.Uniform();
      p_high(i, e) = p_low(i, e) + power.Uniform();
    }
  Channel::PacketOutcomes(h, p_low, e1, low);
  Channel::PacketOutcomes(h, p_high, e1, high);
  EXPECT_TRUE((low.array() <= high.array()).all());
  EXPECT_GT(high.sum(), low.sum() + 100);  // the extra power delivers packets (the check is not empty)
}

}  // namespace
}  // namespace wcs::channel

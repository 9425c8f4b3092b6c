// The channel laws: packet success q(h, p) = 1 - exp(-h p) and its mean over Exp(lambda) fading,
// p / (lambda + p), checked by Monte Carlo with the library's own random streams; and the
// validation of ChannelSpec.

#include "wcs/channel/channel.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>
#include <string>
#include <utility>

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

ChannelSpec ValidSpec() {
  ChannelSpec s;
  s.fading_rate = {1.0, 2.0};
  s.observation_state_variance = 0.4;
  s.observation_fading_variance = 0.4;
  return s;
}

TEST(ChannelSpec, ValidSpecPasses) { EXPECT_NO_THROW(ValidSpec().Validate()); }

TEST(ChannelSpec, RejectsNegativeOrNonFiniteVariances) {
  ChannelSpec s = ValidSpec();
  s.observation_state_variance = -0.1;
  EXPECT_THROW(s.Validate(), wcs::InputError);
  s = ValidSpec();
  s.observation_fading_variance = -1e-9;
  EXPECT_THROW(s.Validate(), wcs::InputError);
  s = ValidSpec();
  s.observation_state_variance = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(s.Validate(), wcs::InputError);
  s = ValidSpec();
  s.observation_fading_variance = std::numeric_limits<double>::infinity();
  EXPECT_THROW(s.Validate(), wcs::InputError);
  s = ValidSpec();
  s.observation_state_variance = 0.0;  // zero is allowed: the clean experiment
  s.observation_fading_variance = 0.0;
  EXPECT_NO_THROW(s.Validate());
}

TEST(ChannelSpec, RejectsBadFadingRates) {
  ChannelSpec s = ValidSpec();
  s.fading_rate = {};
  EXPECT_THROW(s.Validate(), wcs::InputError);
  s.fading_rate = {1.0, 0.0};
  EXPECT_THROW(s.Validate(), wcs::InputError);
  s.fading_rate = {-1.0};
  EXPECT_THROW(s.Validate(), wcs::InputError);
  s.fading_rate = {std::numeric_limits<double>::infinity()};
  EXPECT_THROW(s.Validate(), wcs::InputError);
}

TEST(ChannelSpec, ErrorNamesTheField) {
  ChannelSpec s = ValidSpec();
  s.observation_fading_variance = -2.0;
  try {
    s.Validate();
    FAIL() << "expected wcs::InputError";
  } catch (const wcs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fading_variance"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wcs::channel

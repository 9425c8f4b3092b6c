// The channel model options through the environment (docs/channel-models.md): Gauss-Markov
// fading gives every episode the same numbers whatever batch it runs in (so a seed gives the
// same results for any thread count) and common random numbers still work (FollowDraws); the
// SINR law's success frequency at equal powers matches exp(-lambda gamma sigma2 / p) through
// Environment::Step; myopic-optimal is refused for a law it does not optimise, and wcs dp's
// reference for any channel but the paper's.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/rl/dp.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/presets.h"

namespace wcs::rl {
namespace {

ScenarioSpec GaussMarkovScenario(double rho) {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy, 4);
  s.channel.fading = channel::FadingModel::kGaussMarkov;
  s.channel.correlation.assign(4, rho);
  s.channel.shadowing_db = 3.0;
  return s;
}

TEST(ChannelEnvironment, GaussMarkovEpisodesAreTheSameInAnyBatch) {
  const System sys(GaussMarkovScenario(0.9));
  Environment whole(sys, 8), part(sys, 3);
  whole.Reset(5, 100, 8);
  part.Reset(5, 105, 3);  // global episodes 105..107 = columns 5..7 of the whole batch
  const Matrix p = Matrix::Constant(4, 8, 0.3);
  for (int t = 0; t < 20; ++t) {
    whole.Observe();
    part.Observe();
    EXPECT_EQ(Matrix(whole.h().rightCols(3)), Matrix(part.h())) << "step " << t;
    EXPECT_EQ(Matrix(whole.h_obs().rightCols(3)), Matrix(part.h_obs())) << "step " << t;
    whole.Step(p);
    part.Step(p.leftCols(3));
    EXPECT_EQ(Matrix(whole.x().rightCols(3)), Matrix(part.x())) << "step " << t;
  }
}

TEST(ChannelEnvironment, FollowersShareTheLeadersGaussMarkovFading) {
  const System sys(GaussMarkovScenario(0.5));
  Environment lead(sys, 4), follow(sys, 4), alone(sys, 4);
  for (Environment* e : {&lead, &follow, &alone}) e->Reset(9, 0, 4);
  follow.FollowDraws(&lead);
  const Matrix p1 = Matrix::Constant(4, 4, 0.75), p2 = Matrix::Constant(4, 4, 0.1);
  for (int t = 0; t < 10; ++t) {
    lead.Observe();
    follow.Observe();
    alone.Observe();
    EXPECT_EQ(Matrix(follow.h()), Matrix(lead.h()));
    EXPECT_EQ(Matrix(alone.h()), Matrix(lead.h()));
    lead.Step(p1);
    follow.Step(p2);
    alone.Step(p2);
    EXPECT_EQ(Matrix(follow.x()), Matrix(alone.x()));  // the same draws as drawing them again
  }
}

TEST(ChannelEnvironment, SinrSuccessFrequencyThroughStepMatchesTheClosedForm) {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy, 3);
  s.channel.success = channel::SuccessModel::kSinrThreshold;
  s.channel.threshold = 1.5;
  s.channel.noise = 0.2;
  s.plants[1].fading_rate = 2.0;
  const System sys(s);
  constexpr int kN = 5000, kSteps = 20;
  Environment env(sys, kN);
  env.Reset(3, 0, kN);
  const double p = s.p_max / 3;
  const Matrix P = Matrix::Constant(3, kN, p);
  Vector sum = Vector::Zero(3);
  for (int t = 0; t < kSteps; ++t) {
    env.Observe();
    env.Step(P);
    sum += env.success().rowwise().sum();
  }
  const double n = double{kN} * kSteps;
  for (int i = 0; i < 3; ++i) {
    const double want = std::exp(-s.plants[i].fading_rate * 1.5 * 0.2 / p);
    EXPECT_NEAR(sum[i] / n, want, 4 * std::sqrt(want * (1 - want) / n)) << "plant " << i;
  }
}

TEST(ChannelEnvironment, MyopicOptimalIsRefusedForOtherSuccessLawsOnly) {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy, 3);
  s.channel.success = channel::SuccessModel::kSinrThreshold;
  const System sinr(s);
  try {
    MakePolicy("myopic-optimal", sinr);
    FAIL() << "myopic-optimal accepted the sinr-threshold law";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("exponential success law"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(MakePolicy("equal", sinr));
  EXPECT_NO_THROW(MakePolicy("control-aware", sinr));
  const System gm(GaussMarkovScenario(0.9));  // the exponential law over any fading: water-filling is exact
  EXPECT_NO_THROW(MakePolicy("myopic-optimal", gm));
}

// The paper's channel, and Gauss-Markov fading alone for one plant (rl::GaussMarkovCost); with
// shadowing on top, or another success law, wcs dp refuses.
TEST(ChannelEnvironment, DpRefusesEveryChannelButThePapersAndOnePlantGaussMarkov) {
  ScenarioSpec s = PaperScenario(PaperExperiment::kClean, 1);
  EXPECT_NO_THROW(DpPlants(System(s), "x.yaml"));
  s.channel.fading = channel::FadingModel::kGaussMarkov;
  s.channel.correlation = {0.5};
  EXPECT_NO_THROW(DpPlants(System(s), "x.yaml"));
  s.channel.shadowing_db = 2.0;
  try {
    DpPlants(System(s), "x.yaml");
    FAIL() << "wcs dp accepted Gauss-Markov fading with shadowing";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x.yaml: channel: expected the paper's channel"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wcs::rl

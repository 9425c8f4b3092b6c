// rl::System and rl::Environment against the model of docs/model.md, stepped by hand with
// allocations that make every packet arrive or every packet get lost, so the expected next state is
// known in closed form from the test's own scalar discretisation and LQR.

#include "wcs/rl/environment.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <ostream>
#include <vector>

#include <gtest/gtest.h>

#include "tests/rl/paper_scenario.h"
#include "tests/support/simd_targets.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/scenario.h"

namespace wcs::rl {

// Readable parameter names in test output (found by argument-dependent lookup).
void PrintTo(LossAction a, std::ostream* os) { *os << ToString(a); }

namespace {

using testing::ScalarClosedLoop;
using testing::ScalarModel;

// (A, B) come from CVODE at rtol 1e-13 and K from the DARE solver at ~1e-15: 1e-11 relative per
// step keeps a wide margin but fails for any wrong coefficient (errors >= 1e-3).
constexpr double kStepRelTol = 1e-11;
// A power so large that exp(-h p) underflows to 0 for every fading value RandomStream can draw
// (h >= -log(1 - 2^-54) ~ 5.6e-17): every packet arrives with probability exactly 1.
constexpr double kHugePower = 1e30;
constexpr int kEpisodes = 64;

ScenarioSpec NoiselessSpec(double p_max) {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy);
  s.p_max = p_max;
  s.observation_state_variance = 0.0;
  s.observation_fading_variance = 0.0;
  for (PlantSpec& p : s.plants) p.process_noise = Matrix::Zero(1, 1);
  return s;
}

std::vector<ScalarModel> PaperModels() {
  std::vector<ScalarModel> models;
  for (double alpha : testing::PaperAlphas(10)) models.push_back(ScalarClosedLoop(alpha, 0.1));
  return models;
}

TEST(System, ScalarPlantsGetTheClosedFormDiscretisationAndLqrGain) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const std::vector<ScalarModel> models = PaperModels();
  ASSERT_EQ(sys.m(), 10);
  ASSERT_EQ(sys.state_dim(), 10);
  for (int i = 0; i < 10; ++i) {
    const PlantModel& pm = sys.plants()[i];
    EXPECT_NEAR(pm.discretisation.A(0, 0), models[i].a, kStepRelTol * models[i].a) << pm.name;
    EXPECT_NEAR(pm.discretisation.B(0, 0), models[i].b, kStepRelTol * models[i].b) << pm.name;
    EXPECT_NEAR(pm.K(0, 0), models[i].K, 1e-9 * models[i].K) << pm.name;
    EXPECT_EQ(pm.offset, i);
  }
}

TEST(EnvironmentLinearMode, EveryPacketArrivingGivesTheClosedLoopStep) {
  const System sys(NoiselessSpec(kHugePower));
  const std::vector<ScalarModel> models = PaperModels();
  Environment env(sys, kEpisodes);
  env.Reset(11, 0, kEpisodes);
  const Matrix p = Matrix::Constant(10, kEpisodes, kHugePower / 10);
  for (int t = 0; t < 5; ++t) {
    const Matrix x = env.x();
    env.Observe();
    env.Step(p);
    EXPECT_EQ(env.success().minCoeff(), 1.0) << "step " << t;
    for (int e = 0; e < kEpisodes; ++e) {
      double cost = 0.0;
      for (int i = 0; i < 10; ++i) {
        const ScalarModel& m = models[i];
        const double expected = (m.a - m.b * m.K) * x(i, e);  // x+ = (A - B K) x
        ASSERT_NEAR(env.x()(i, e), expected, kStepRelTol * std::abs(x(i, e)) + 1e-300)
            << "plant " << i << " episode " << e << " step " << t;
        EXPECT_NEAR(env.u_applied()(i, e), -m.K * x(i, e), 1e-9 * std::abs(m.K * x(i, e)));
        cost += env.x()(i, e) * env.x()(i, e);
      }
      EXPECT_NEAR(env.stage_cost()[e], cost, 1e-14 * cost);  // r = sum_i x_i' Q_i x_i, Q = 1
    }
  }
  EXPECT_EQ(env.step(), 5);
}

TEST(EnvironmentLinearMode, EveryPacketLostGivesTheOpenLoopStep) {
  const System sys(NoiselessSpec(3.0));
  const std::vector<ScalarModel> models = PaperModels();
  Environment env(sys, kEpisodes);
  env.Reset(12, 0, kEpisodes);
  const Matrix p = Matrix::Zero(10, kEpisodes);  // q(h, 0) = 0: every packet is lost
  for (int t = 0; t < 5; ++t) {
    const Matrix x = env.x();
    env.Observe();
    env.Step(p);
    EXPECT_EQ(env.success().maxCoeff(), 0.0);
    EXPECT_EQ(env.u_applied().cwiseAbs().maxCoeff(), 0.0);  // u* = 0 applied
    for (int e = 0; e < kEpisodes; ++e)
      for (int i = 0; i < 10; ++i)
        ASSERT_NEAR(env.x()(i, e), models[i].a * x(i, e), kStepRelTol * std::abs(x(i, e)) + 1e-300);
  }
}

TEST(EnvironmentLinearMode, ProcessNoiseAfterALostPacketIsStandardNormal) {
  // With W = 1, x+ - A x = w ~ N(0, 1): check mean and variance of 10 plants x 2000 episodes.
  ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy);
  const System sys(spec);
  const std::vector<ScalarModel> models = PaperModels();
  constexpr int kN = 2000;
  Environment env(sys, kN);
  env.Reset(13, 0, kN);
  const Matrix x = env.x();
  env.Observe();
  env.Step(Matrix::Zero(10, kN));
  double sum = 0, sum2 = 0;
  for (int e = 0; e < kN; ++e)
    for (int i = 0; i < 10; ++i) {
      const double w = env.x()(i, e) - models[i].a * x(i, e);
      sum += w;
      sum2 += w * w;
    }
  const double n = 10.0 * kN, mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 4.0 * std::sqrt(1.0 / n));  // 4 standard errors
  EXPECT_NEAR(var, 1.0, 4.0 * std::sqrt(2.0 / n));    // Var of a normal sample variance: 2 / n
  // Initial state x0 ~ N(0, S0 = 1).
  EXPECT_NEAR(x.mean(), 0.0, 4.0 * std::sqrt(1.0 / n));
  EXPECT_NEAR(x.squaredNorm() / n, 1.0, 4.0 * std::sqrt(2.0 / n));
}

TEST(EnvironmentObserve, ObservationNoiseHasTheScenarioVariances) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  constexpr int kN = 2000;
  Environment env(sys, kN);
  env.Reset(14, 0, kN);
  env.Observe();
  const Matrix vx = env.x_obs() - env.x(), vh = env.h_obs() - env.h();
  const double n = static_cast<double>(vx.size());
  // v ~ N(0, 0.4): mean SE sqrt(0.4 / n), variance SE 0.4 sqrt(2 / n).
  EXPECT_NEAR(vx.mean(), 0.0, 4.0 * std::sqrt(0.4 / n));
  EXPECT_NEAR(vx.squaredNorm() / n, 0.4, 4.0 * 0.4 * std::sqrt(2.0 / n));
  EXPECT_NEAR(vh.mean(), 0.0, 4.0 * std::sqrt(0.4 / n));
  EXPECT_NEAR(vh.squaredNorm() / n, 0.4, 4.0 * 0.4 * std::sqrt(2.0 / n));
  // h ~ Exp(1): mean 1, SE 1 / sqrt(n); never negative, while h_obs may be (the raw noisy value).
  EXPECT_NEAR(env.h().mean(), 1.0, 4.0 / std::sqrt(n));
  EXPECT_GT(env.h().minCoeff(), 0.0);
  EXPECT_LT(env.h_obs().minCoeff(), 0.0);
}

TEST(EnvironmentObserve, NoiselessObservationsEqualTheTrueValues) {
  const System sys(NoiselessSpec(3.0));
  Environment env(sys, kEpisodes);
  env.Reset(15, 0, kEpisodes);
  env.Observe();
  EXPECT_EQ(Matrix(env.x_obs() - env.x()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(Matrix(env.h_obs() - env.h()).cwiseAbs().maxCoeff(), 0.0);
}

class EnvironmentLossAction : public ::testing::TestWithParam<LossAction> {};

TEST_P(EnvironmentLossAction, LostPacketAppliesOperatingPointOrHoldsLastReceivedInput) {
  ScenarioSpec spec = NoiselessSpec(kHugePower);
  spec.loss_action = GetParam();
  const System sys(spec);
  const std::vector<ScalarModel> models = PaperModels();
  Environment env(sys, kEpisodes);
  env.Reset(16, 0, kEpisodes);
  const Matrix arrive = Matrix::Constant(10, kEpisodes, kHugePower / 10), lose = Matrix::Zero(10, kEpisodes);

  // Step 0, lost before anything ever arrived: both actions apply u* = 0.
  Matrix x = env.x();
  env.Observe();
  env.Step(lose);
  EXPECT_EQ(env.u_applied().cwiseAbs().maxCoeff(), 0.0);
  // Step 1, arrives: u = -K x1 is applied and remembered.
  x = env.x();
  env.Observe();
  env.Step(arrive);
  const Matrix u_received = env.u_applied();
  // Steps 2 and 3, lost: hold keeps applying u_received, operating-point applies 0.
  for (int t = 2; t < 4; ++t) {
    x = env.x();
    env.Observe();
    env.Step(lose);
    for (int e = 0; e < kEpisodes; ++e)
      for (int i = 0; i < 10; ++i) {
        const ScalarModel& m = models[i];
        const double u = GetParam() == LossAction::kHold ? u_received(i, e) : 0.0;
        EXPECT_EQ(env.u_applied()(i, e), u);
        ASSERT_NEAR(env.x()(i, e), m.a * x(i, e) + m.b * u, kStepRelTol * (std::abs(x(i, e)) + std::abs(u)));
      }
  }
  // The two actions really differ: the held inputs are not zero.
  EXPECT_GT(u_received.cwiseAbs().minCoeff(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Actions, EnvironmentLossAction,
                         ::testing::Values(LossAction::kOperatingPoint, LossAction::kHold),
                         [](const ::testing::TestParamInfo<LossAction>& param_info) {
                           return param_info.param == LossAction::kHold ? "Hold" : "OperatingPoint";
                         });

TEST(EnvironmentController, UsesTrueStateByDefaultAndObservedStateWhenAsked) {
  for (bool use_obs : {false, true}) {
    ScenarioSpec spec = NoiselessSpec(kHugePower);
    spec.observation_state_variance = 0.4;
    spec.controller_uses_observation = use_obs;
    const System sys(spec);
    const std::vector<ScalarModel> models = PaperModels();
    Environment env(sys, kEpisodes);
    env.Reset(17, 0, kEpisodes);
    const Matrix x = env.x();
    env.Observe();
    const Matrix x_obs = env.x_obs();
    env.Step(Matrix::Constant(10, kEpisodes, kHugePower / 10));
    for (int e = 0; e < kEpisodes; ++e)
      for (int i = 0; i < 10; ++i) {
        const ScalarModel& m = models[i];
        const double xc = use_obs ? x_obs(i, e) : x(i, e);
        ASSERT_NEAR(env.x()(i, e), m.a * x(i, e) - m.b * m.K * xc, kStepRelTol * (std::abs(x(i, e)) + std::abs(xc)))
            << "controller_uses_observation " << use_obs;
      }
  }
}

// A system with a scalar plant and a coupled unstable two-state linear plant, for comparing the
// three dynamics modes on linear plants.
ScenarioSpec MixedLinearSpec(Dynamics dynamics) {
  ScenarioSpec s;
  s.dynamics = dynamics;
  s.p_max = 2.0;
  s.plants.push_back(PaperPlant("scalar", 1.5));
  Matrix Ac(2, 2), Bc(2, 1);
  Ac << 0.0, 1.0, 2.0, -0.5;  // eigenvalues 1.19 and -1.69
  Bc << 0.0, 1.0;
  PlantSpec osc;
  osc.name = "oscillator";
  osc.plant = std::make_shared<plants::LinearPlant>(Ac, Bc);
  osc.controller_Q = Matrix::Identity(2, 2);
  osc.controller_R = Matrix::Constant(1, 1, 0.1);
  osc.process_noise = 0.5 * Matrix::Identity(2, 2);
  osc.initial_covariance = Matrix::Identity(2, 2);
  osc.cost_Q = Matrix::Identity(2, 2);
  osc.fading_rate = 0.5;
  s.plants.push_back(osc);
  s.observation_state_variance = 0.4;
  s.observation_fading_variance = 0.4;
  s.integrator.rtol = 1e-11;
  s.integrator.atol = 1e-13;
  return s;
}

// Steps both systems with the same allocations (split equally) and returns the largest state
// difference relative to max(1, |x|) over 40 steps.
double MaxModeDifference(const System& a, const System& b, int* losses) {
  constexpr int kN = 64, kT = 40;
  Environment ea(a, kN), eb(b, kN);
  ea.Reset(21, 0, kN);
  eb.Reset(21, 0, kN);
  const Matrix p = Matrix::Constant(2, kN, 1.0);
  double worst = 0.0;
  *losses = 0;
  for (int t = 0; t < kT; ++t) {
    ea.Observe();
    eb.Observe();
    ea.Step(p);
    eb.Step(p);
    EXPECT_EQ(Matrix(ea.success()), Matrix(eb.success()));
    *losses += static_cast<int>((1.0 - ea.success().array()).sum());
    const Matrix xa = ea.x(), xb = eb.x();
    worst = std::max(worst, ((xa - xb).array().abs() / xb.array().abs().max(1.0)).maxCoeff());
  }
  return worst;
}

TEST(EnvironmentDynamics, LinearisedModeOnLinearPlantsEqualsLinearMode) {
  const System linear(MixedLinearSpec(Dynamics::kLinear));
  const System linearised(MixedLinearSpec(Dynamics::kLinearised));
  int losses = 0;
  EXPECT_EQ(MaxModeDifference(linearised, linear, &losses), 0.0);  // same (A, B): bitwise equal
  EXPECT_GT(losses, 0);
}

TEST(EnvironmentDynamics, NonlinearModeOnLinearPlantsMatchesLinearModeToIntegratorTolerance) {
  const System linear(MixedLinearSpec(Dynamics::kLinear));
  const System nonlinear(MixedLinearSpec(Dynamics::kNonlinear));
  int losses = 0;
  const double diff = MaxModeDifference(nonlinear, linear, &losses);
  // CVODE at rtol 1e-11 over 40 intervals: relative error ~40 * 1e-11 times the loop gain.
  constexpr double kModeTol = 1e-8;
  EXPECT_LT(diff, kModeTol);
  EXPECT_GT(diff, 0.0);  // it really was integrated, not stepped with (A, B)
  EXPECT_GT(losses, 0);
  std::printf("[ measure  ] nonlinear vs linear mode on linear plants: max relative difference %.3e\n", diff);
}

// The all-scalar fast path (Environment::StepScalarDiscrete, the loops of rl/scalar_step.h
// compiled for each target) against the general path of Environment::Step, which takes Eigen
// blocks and Channel::Outcomes: the same scenario with input limits no input can reach takes the
// general path. On the same draws the two must agree to the bit, on every target, with 13 plants
// (a remainder in every vector width), one of them runaway so that some episodes diverge and others do not, for
// both loss actions and both controller inputs.
class ScalarFastPathOnEveryTarget : public wcs::testing::OnEveryTarget {};

TEST_P(ScalarFastPathOnEveryTarget, IsTheGeneralPathToTheBit) {
  constexpr int kPlants = 13, kBatch = 37, kSteps = 40;
  for (const LossAction loss : {LossAction::kOperatingPoint, LossAction::kHold}) {
    for (const bool uses_observation : {false, true}) {
      ScenarioSpec fast = PaperScenario(PaperExperiment::kNoisy, kPlants);
      fast.plants[5] = PaperPlant("runaway", 80.0);
      fast.loss_action = loss;
      fast.controller_uses_observation = uses_observation;
      ScenarioSpec general = fast;
      for (PlantSpec& ps : general.plants) {
        ps.input_limits.resize(1, 2);
        ps.input_limits << -1e300, 1e300;
      }
      const System sf(fast), sg(general);
      Environment ef(sf, kBatch), eg(sg, kBatch);
      ASSERT_FALSE(ef.has_input_limits());
      ASSERT_TRUE(eg.has_input_limits());
      ef.Reset(7, 100, kBatch);
      eg.Reset(7, 100, kBatch);
      random::RandomStream powers(11, random::Purpose::kTest, 0, 0);
      Matrix p(kPlants, kBatch);
      long long arrived = 0, lost = 0;
      const std::string where = std::string(ToString(loss)) + (uses_observation ? ", observed state" : ", true state");
      for (int t = 0; t < kSteps; ++t) {
        ef.Observe();
        eg.Observe();
        for (int e = 0; e < kBatch; ++e)
          for (int i = 0; i < kPlants; ++i) p(i, e) = (i + e + t) % 7 == 0 ? 0.0 : 0.6 * powers.Uniform();
        // The runaway plant (A = e^8 per step): every packet of the first 18 episodes arrives,
        // none of the others' (which diverge past 1e100 near step 29).
        for (int e = 0; e < kBatch; ++e) p(5, e) = e < 18 ? kHugePower : 0.0;
        ef.Step(p);
        eg.Step(p);
        const std::string at = where + ", step " + std::to_string(t);
        ASSERT_EQ(ef.x(), eg.x()) << at;
        ASSERT_EQ(ef.success(), eg.success()) << at;
        ASSERT_EQ(ef.u_applied(), eg.u_applied()) << at;
        for (int e = 0; e < kBatch; ++e) {
          ASSERT_EQ(ef.diverged(e), eg.diverged(e)) << at << ", episode " << e;
          const double cf = ef.stage_cost()[e], cg = eg.stage_cost()[e];
          ASSERT_TRUE(cf == cg) << at << ", episode " << e << ": " << cf << " vs " << cg;
        }
        arrived += static_cast<long long>(ef.success().sum());
        lost += static_cast<long long>(kPlants) * kBatch - static_cast<long long>(ef.success().sum());
      }
      int diverged = 0;
      for (int e = 0; e < kBatch; ++e) diverged += ef.diverged(e);
      EXPECT_GT(diverged, 0) << where;
      EXPECT_LT(diverged, kBatch) << where;
      EXPECT_GT(arrived, 0) << where;
      EXPECT_GT(lost, 0) << where;
    }
  }
}

WCS_INSTANTIATE_ON_EVERY_TARGET(ScalarFastPathOnEveryTarget);

TEST(System, RejectsNonlinearPlantInLinearMode) {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy);
  PlantSpec p = s.plants[0];
  p.name = "pendulum";
  p.plant = std::make_shared<plants::PendulumPlant>(plants::PendulumParams{});
  p.controller_Q = Matrix::Identity(2, 2);
  p.process_noise = Matrix::Identity(2, 2);
  p.initial_covariance = Matrix::Identity(2, 2);
  p.cost_Q = Matrix::Identity(2, 2);
  s.plants.push_back(p);
  EXPECT_THROW(System{s}, wcs::InputError);
  s.dynamics = Dynamics::kLinearised;
  EXPECT_NO_THROW(System{s});
}

}  // namespace
}  // namespace wcs::rl

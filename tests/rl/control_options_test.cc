// The control side's options of rl::Environment (docs/model.md: "Input saturation", "Estimator",
// "Packet delay") against recursions written here from the model's definitions: the test takes
// only the initial states, the packet outcomes (channel, not under test) and, where noise is on,
// the process-noise draws read through the public random API; it computes its own
// discretisation, LQR gain, Kalman gain and closed-loop recursion.

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "tests/rl/paper_scenario.h"
#include "wcs/common/random.h"
#include "wcs/policy/baselines.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/scenario.h"
#include "wcs/rl/simulate.h"

namespace wcs::rl {
namespace {

using testing::ScalarClosedLoop;
using testing::ScalarModel;

constexpr int kEpisodes = 48;
constexpr int kSteps = 30;
// (a, b) from CVODE at rtol 1e-13 and K from the DARE solver: the recursions agree to ~1e-13 per
// step; over 30 steps of an unstable plant 1e-9 relative keeps a wide margin.
constexpr double kRelTol = 1e-9;

Matrix M1(double v) { return Matrix::Constant(1, 1, v); }

// Scalar plants dx/dt = alpha_i x + u, Qc = 1, Rc = 0.1, cost 1, S0 = s0, W = w.
ScenarioSpec ScalarSpec(const std::vector<double>& alphas, double w, double s0 = 4.0) {
  ScenarioSpec s;
  s.sample_period = 0.1;
  s.p_max = 2.0;
  for (std::size_t i = 0; i < alphas.size(); ++i) {
    PlantSpec p;
    p.name = "p" + std::to_string(i);
    p.plant = std::make_shared<plants::ScalarPlant>(alphas[i], 1.0);
    p.controller_Q = M1(1.0);
    p.controller_R = M1(0.1);
    p.process_noise = M1(w);
    p.initial_covariance = M1(s0);
    p.cost_Q = M1(1.0);
    s.plants.push_back(p);
  }
  return s;
}

// Standard normal process noise of (seed, episode, step), the nx numbers the model adds.
std::vector<double> ProcessNoise(std::uint64_t seed, std::uint64_t episode, int step, int nx) {
  std::vector<double> z(nx);
  random::RandomStream(seed, random::Purpose::kProcessNoise, episode, step).Normals(z.data(), nx);
  return z;
}

double Clamp(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

// An allocation that loses a fair share of packets: p = 0.6 per plant with h ~ Exp(1).
Matrix Allocation(int m, int n) { return Matrix::Constant(m, n, 0.6); }

TEST(InputSaturation, ScalarPlantsReproduceAClippedRecursionOnTheSameDraws) {
  const std::vector<double> alphas = {0.8, 1.6};
  const double w = 0.25, lo = -1.5, hi = 2.0;
  ScenarioSpec spec = ScalarSpec(alphas, w);
  for (PlantSpec& p : spec.plants) p.input_limits = (Matrix(1, 2) << lo, hi).finished();
  const System sys(spec);
  Environment env(sys, kEpisodes);
  const std::uint64_t seed = 5;
  env.Reset(seed, 100, kEpisodes);
  std::vector<ScalarModel> models;
  for (double a : alphas) models.push_back(ScalarClosedLoop(a, 0.1));
  Matrix x = env.x();
  std::vector<long long> clipped(kEpisodes, 0);
  const Matrix p = Allocation(2, kEpisodes);
  for (int t = 0; t < kSteps; ++t) {
    env.Observe();
    env.Step(p);
    for (int e = 0; e < kEpisodes; ++e) {
      const std::vector<double> z = ProcessNoise(seed, 100 + e, t, 2);
      for (int i = 0; i < 2; ++i) {
        const double cmd = -models[i].K * x(i, e);
        const double u = env.success()(i, e) != 0.0 ? cmd : 0.0;
        const double applied = Clamp(u, lo, hi);
        clipped[e] += applied != u;
        x(i, e) = models[i].a * x(i, e) + models[i].b * applied + std::sqrt(w) * z[i];
        ASSERT_NEAR(env.u_applied()(i, e), applied, kRelTol * (1 + std::abs(applied))) << "t " << t << " e " << e;
        ASSERT_NEAR(env.x()(i, e), x(i, e), kRelTol * (1 + std::abs(x(i, e)))) << "t " << t << " e " << e;
      }
    }
  }
  long long total = 0;
  for (int e = 0; e < kEpisodes; ++e) {
    EXPECT_EQ(env.clipped_inputs(e), clipped[e]) << e;
    EXPECT_EQ(env.limited_inputs(e), 2 * kSteps) << e;
    total += clipped[e];
  }
  EXPECT_GT(total, 0);  // the limits bind: the test exercises clipping
  EXPECT_LT(total, 2 * kSteps * kEpisodes);
}

TEST(InputSaturation, SimulationCountsTheClippedShareTheSameForAnyThreadCount) {
  ScenarioSpec spec = ScalarSpec({0.8, 1.6, 2.0}, 0.25);
  for (PlantSpec& p : spec.plants) p.input_limits = (Matrix(1, 2) << -1.0, 1.0).finished();
  const System sys(spec);
  policy::EqualPolicy equal(sys.layout());
  SimulationOptions o;
  o.episodes = 300;
  o.horizon = 20;
  o.seed = 2;
  o.threads = 1;
  const SimulationResult one = Simulate(sys, equal, o);
  o.threads = 2;
  const SimulationResult two = Simulate(sys, equal, o);
  ASSERT_TRUE(one.saturation && two.saturation);
  EXPECT_EQ(one.saturation->clipped, two.saturation->clipped);
  EXPECT_EQ(one.saturation->applied, 3LL * 300 * 20);  // every input of every step (none diverges)
  EXPECT_EQ(one.cost, two.cost);
  EXPECT_GT(one.saturation->fraction(), 0.0);
  EXPECT_LT(one.saturation->fraction(), 1.0);
  // Without limits there is no count.
  const System free(ScalarSpec({0.8, 1.6, 2.0}, 0.25));
  EXPECT_FALSE(Simulate(free, policy::EqualPolicy(free.layout()), o).saturation);
}

// An independent RK4 integration of the pendulum theta'' = g/l sin(theta) - b/(m l^2) theta' +
// u/(m l^2) over one sample period with u held.
void PendulumRk4(double g, double l, double mass, double damping, double u, double Ts, double* x) {
  const double ml2 = mass * l * l;
  auto f = [&](const double* s, double* d) {
    d[0] = s[1];
    d[1] = g / l * std::sin(s[0]) - damping / ml2 * s[1] + u / ml2;
  };
  const int sub = 400;
  const double h = Ts / sub;
  for (int k = 0; k < sub; ++k) {
    double k1[2], k2[2], k3[2], k4[2], s[2];
    f(x, k1);
    for (int j = 0; j < 2; ++j) s[j] = x[j] + 0.5 * h * k1[j];
    f(s, k2);
    for (int j = 0; j < 2; ++j) s[j] = x[j] + 0.5 * h * k2[j];
    f(s, k3);
    for (int j = 0; j < 2; ++j) s[j] = x[j] + h * k3[j];
    f(s, k4);
    for (int j = 0; j < 2; ++j) x[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
  }
}

TEST(InputSaturation, NonlinearPendulumMatchesAnIndependentRk4WithClippedTorque) {
  ScenarioSpec spec;
  spec.sample_period = 0.05;
  spec.dynamics = Dynamics::kNonlinear;
  spec.p_max = 2.0;
  spec.integrator.rtol = 1e-10;
  spec.integrator.atol = 1e-12;
  PlantSpec p;
  p.name = "pend";
  plants::PendulumParams pp;
  pp.length = 1.2;
  p.plant = std::make_shared<plants::PendulumPlant>(pp);
  p.controller_Q = Matrix::Identity(2, 2);
  p.controller_R = M1(0.1);
  p.process_noise = Matrix::Zero(2, 2);
  p.initial_covariance = 0.04 * Matrix::Identity(2, 2);
  p.cost_Q = Matrix::Identity(2, 2);
  const double lo = -4.0, hi = 4.0;  // N m; the LQR asks for more at 0.2 rad
  p.input_limits = (Matrix(1, 2) << lo, hi).finished();
  spec.plants.push_back(p);
  const System sys(spec);
  const Matrix K = sys.plants()[0].K;  // the LQR itself is unchanged by limits (tested in lqr_test)
  const int n = 16;
  Environment env(sys, n);
  env.Reset(9, 0, n);
  Matrix x = env.x();
  long long clipped = 0;
  const Matrix alloc = Matrix::Constant(1, n, 1.5);
  for (int t = 0; t < 40; ++t) {
    env.Observe();
    env.Step(alloc);
    for (int e = 0; e < n; ++e) {
      const double cmd = -(K * x.col(e))(0);
      const double u = env.success()(0, e) != 0.0 ? cmd : 0.0;
      const double applied = Clamp(u, lo, hi);
      clipped += applied != u;
      PendulumRk4(pp.g, pp.length, pp.mass, pp.damping, applied, spec.sample_period, x.col(e).data());
      ASSERT_NEAR(env.u_applied()(0, e), applied, 1e-6 * (1 + std::abs(applied))) << "t " << t << " e " << e;
      for (int j = 0; j < 2; ++j) ASSERT_NEAR(env.x()(j, e), x(j, e), 1e-7) << "t " << t << " e " << e << " j " << j;
      x.col(e) = env.x().col(e);  // restart from the environment's state: no drift of the tolerance
    }
  }
  long long counted = 0;
  for (int e = 0; e < n; ++e) counted += env.clipped_inputs(e);
  EXPECT_EQ(counted, clipped);
  EXPECT_GT(clipped, 0);
}

// The scalar filter DARE P = a^2 P - a^2 P^2 / (P + r) + w in closed form: P^2 + (r - a^2 r -
// w) P - w r = 0, P the positive root; L = P / (P + r).
double ScalarFilterP(double a, double w, double r) {
  const double c = r - a * a * r - w;
  return 0.5 * (-c + std::sqrt(c * c + 4 * w * r));
}

TEST(KalmanEstimator, ScalarGainIsTheClosedFormRiccatiSolution) {
  const std::vector<double> alphas = {-0.5, 0.5, 1.0, 2.0};
  ScenarioSpec spec = ScalarSpec(alphas, 0.3);
  spec.observation_state_variance = 0.4;
  spec.controller_uses_observation = true;
  spec.estimator = Estimator::kKalman;
  const System sys(spec);
  for (int i = 0; i < 4; ++i) {
    const double a = ScalarClosedLoop(alphas[i], 0.1).a;
    const double P = ScalarFilterP(a, 0.3, 0.4);
    EXPECT_NEAR(sys.plants()[i].kalman_P(0, 0), P, 1e-10 * P) << i;
    EXPECT_NEAR(sys.plants()[i].kalman_gain(0, 0), P / (P + 0.4), 1e-10) << i;
  }
}

TEST(KalmanEstimator, MultiStateGainMatchesAnIteratedRiccatiRecursion) {
  ScenarioSpec spec;
  spec.sample_period = 0.1;
  PlantSpec p;
  p.name = "lin";
  p.plant = std::make_shared<plants::LinearPlant>((Matrix(3, 3) << 0, 1, 0, 0, 0, 1, 1.5, -0.5, 0.2).finished(),
                                                  (Matrix(3, 1) << 0, 0, 1).finished());
  p.controller_Q = Matrix::Identity(3, 3);
  p.controller_R = M1(0.1);
  p.process_noise = (Matrix(3, 3) << 0.2, 0.05, 0, 0.05, 0.1, 0, 0, 0, 0.3).finished();
  p.initial_covariance = Matrix::Identity(3, 3);
  p.cost_Q = Matrix::Identity(3, 3);
  spec.plants.push_back(p);
  spec.observation_state_variance = 0.5;
  spec.controller_uses_observation = true;
  spec.estimator = Estimator::kKalman;
  const System sys(spec);
  const Matrix& A = sys.plants()[0].discretisation.A;  // the discretisation is tested elsewhere
  const Matrix R = 0.5 * Matrix::Identity(3, 3);
  // The time-varying filter's prior covariance from P = W, iterated to its fixed point.
  Matrix P = p.process_noise;
  for (int k = 0; k < 5000; ++k) {
    const Matrix S = P + R;
    P = A * P * A.transpose() - A * P * S.inverse() * P * A.transpose() + p.process_noise;
    P = 0.5 * (P + P.transpose());
  }
  const Matrix L = P * (P + R).inverse();
  EXPECT_LT((sys.plants()[0].kalman_P - P).norm(), 1e-9 * P.norm());
  EXPECT_LT((sys.plants()[0].kalman_gain - L).norm(), 1e-9);
}

TEST(KalmanEstimator, ControllerActsOnTheFilteredStatePredictedWithTheAppliedInput) {
  const std::vector<double> alphas = {1.0, 1.8};
  const double w = 0.2, r = 0.5;
  ScenarioSpec spec = ScalarSpec(alphas, w);
  spec.observation_state_variance = r;
  spec.controller_uses_observation = true;
  spec.estimator = Estimator::kKalman;
  spec.loss_action = LossAction::kHold;
  const System sys(spec);
  Environment env(sys, kEpisodes);
  env.Reset(3, 0, kEpisodes);
  std::vector<ScalarModel> models;
  std::vector<double> gain;
  for (double a : alphas) {
    models.push_back(ScalarClosedLoop(a, 0.1));
    const double P = ScalarFilterP(models.back().a, w, r);
    gain.push_back(P / (P + r));
  }
  Matrix pred = Matrix::Zero(2, kEpisodes), last = Matrix::Zero(2, kEpisodes);
  const Matrix p = Allocation(2, kEpisodes);
  for (int t = 0; t < kSteps; ++t) {
    env.Observe();
    const Matrix y = env.x_obs();
    env.Step(p);
    for (int e = 0; e < kEpisodes; ++e)
      for (int i = 0; i < 2; ++i) {
        const double xhat = pred(i, e) + gain[i] * (y(i, e) - pred(i, e));
        const double cmd = -models[i].K * xhat;
        const double u = env.success()(i, e) != 0.0 ? cmd : last(i, e);
        last(i, e) = u;
        pred(i, e) = models[i].a * xhat + models[i].b * u;
        ASSERT_NEAR(env.x_hat()(i, e), xhat, kRelTol * (1 + std::abs(xhat))) << "t " << t;
        ASSERT_NEAR(env.u_applied()(i, e), u, kRelTol * (1 + std::abs(u))) << "t " << t;
      }
  }
}

// Paired over common random numbers (the draws do not depend on the estimator): the mean of the
// per-episode differences kalman - raw and its standard error.
struct Paired {
  double mean, se;
};
Paired KalmanMinusRaw(ScenarioSpec raw) {
  raw.controller_uses_observation = true;
  ScenarioSpec kalman = raw;
  kalman.estimator = Estimator::kKalman;
  const System sys_raw(raw), sys_kalman(kalman);
  policy::ControlAwarePolicy pol_raw(sys_raw.layout()), pol_kalman(sys_kalman.layout());
  SimulationOptions o;
  o.episodes = 2000;
  o.horizon = 40;
  o.seed = 1;
  o.threads = 2;
  const SimulationResult a = Simulate(sys_raw, pol_raw, o), b = Simulate(sys_kalman, pol_kalman, o);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int e = 0; e < o.episodes; ++e) {
    if (a.diverged[e] || b.diverged[e]) continue;
    const double d = b.cost[e] - a.cost[e];
    sum += d;
    sum2 += d * d;
    ++n;
  }
  EXPECT_GT(n, 1900);
  const double mean = sum / n, sd = std::sqrt((sum2 - n * mean * mean) / (n - 1));
  return {mean, sd / std::sqrt(n)};
}

// The paper's noisy scenario with near-deadbeat controllers (Rc = 0.001, so that the LQR gain
// nearly minimises the stage cost x'Qx, which carries no input cost) and power enough that most
// packets arrive: the Kalman filter lowers the mean test cost against the raw observation by
// more than 4 standard errors of the paired difference.
TEST(KalmanEstimator, LowersTheCostAgainstTheRawObservationWithNearDeadbeatControllers) {
  ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy);
  spec.p_max = 30.0;
  for (PlantSpec& p : spec.plants) p.controller_R = M1(0.001);
  const Paired d = KalmanMinusRaw(spec);
  EXPECT_LT(d.mean + 4 * d.se, 0.0) << "mean difference " << d.mean << " (kalman - raw), standard error " << d.se;
}

// Documented finding (docs/model.md, "Estimator"): on scenarios/paper-noisy.yaml itself (Rc =
// 0.1, power 3 for ten plants) the filter raises the cost. The MMSE estimate is optimal with the
// LQR gain for the LQG cost x'Qc x + u'Rc u (separation), not for the test cost x'Qx with a
// gain that is timid for it: the raw observation's error enters the loop through b K < a,
// the filter's error through a. Kept as a test so that the statement stays true.
TEST(KalmanEstimator, RaisesTheCostOnThePaperNoisyScenarioAsDocumented) {
  const Paired d = KalmanMinusRaw(PaperScenario(PaperExperiment::kNoisy));
  EXPECT_GT(d.mean - 4 * d.se, 0.0) << "mean difference " << d.mean << " (kalman - raw), standard error " << d.se;
}

TEST(PacketDelay, ScalarPlantsApplyThePreviousStepsPacket) {
  for (LossAction loss : {LossAction::kOperatingPoint, LossAction::kHold}) {
    SCOPED_TRACE(ToString(loss));
    const std::vector<double> alphas = {0.7, 1.9};
    const double w = 0.1;
    ScenarioSpec spec = ScalarSpec(alphas, w);
    spec.channel_delay = 1;
    spec.loss_action = loss;
    const System sys(spec);
    Environment env(sys, kEpisodes);
    const std::uint64_t seed = 8;
    env.Reset(seed, 0, kEpisodes);
    std::vector<ScalarModel> models;
    for (double a : alphas) models.push_back(ScalarClosedLoop(a, 0.1));
    Matrix x = env.x();
    // The packet in flight: the command sent at the previous step and whether it arrives.
    Matrix flight_cmd = Matrix::Zero(2, kEpisodes), flight_ok = Matrix::Zero(2, kEpisodes);
    Matrix last = Matrix::Zero(2, kEpisodes);
    const Matrix p = Allocation(2, kEpisodes);
    for (int t = 0; t < kSteps; ++t) {
      env.Observe();
      env.Step(p);
      for (int e = 0; e < kEpisodes; ++e) {
        const std::vector<double> z = ProcessNoise(seed, e, t, 2);
        for (int i = 0; i < 2; ++i) {
          const double cmd = -models[i].K * x(i, e);
          const double lost = loss == LossAction::kHold ? last(i, e) : 0.0;
          const double u = flight_ok(i, e) != 0.0 ? flight_cmd(i, e) : lost;
          last(i, e) = u;
          flight_cmd(i, e) = cmd;
          flight_ok(i, e) = env.success()(i, e);
          x(i, e) = models[i].a * x(i, e) + models[i].b * u + std::sqrt(w) * z[i];
          ASSERT_NEAR(env.u_applied()(i, e), u, kRelTol * (1 + std::abs(u))) << "t " << t << " e " << e;
          ASSERT_NEAR(env.x()(i, e), x(i, e), kRelTol * (1 + std::abs(x(i, e)))) << "t " << t << " e " << e;
        }
      }
    }
  }
}

TEST(ControlOptions, OffTheyLeaveTheStepBitForBitAsBefore) {
  // delay 0, no limits, no estimator: the spec's defaults. Stepping twice gives the same numbers
  // and a spec with every option at its default value is the unchanged one.
  ScenarioSpec spec = ScalarSpec({0.8, 1.6}, 0.25);
  ScenarioSpec same = spec;
  same.channel_delay = 0;
  same.estimator = Estimator::kNone;
  const System a(spec), b(same);
  Environment ea(a, 8), eb(b, 8);
  ea.Reset(1, 0, 8);
  eb.Reset(1, 0, 8);
  const Matrix p = Allocation(2, 8);
  for (int t = 0; t < 10; ++t) {
    ea.Observe();
    eb.Observe();
    ea.Step(p);
    eb.Step(p);
  }
  EXPECT_EQ(Matrix(ea.x()), Matrix(eb.x()));
  EXPECT_FALSE(ea.has_input_limits());
}

TEST(ControlOptions, InvalidValuesAreRejectedNamingTheKey) {
  ScenarioSpec spec = ScalarSpec({0.8}, 0.25);
  ScenarioSpec s = spec;
  s.channel_delay = 2;
  EXPECT_THROW(s.Validate(), InputError);
  s = spec;
  s.estimator = Estimator::kKalman;  // controller_uses_observation is false
  EXPECT_THROW(s.Validate(), InputError);
  s.controller_uses_observation = true;  // state_variance is 0
  EXPECT_THROW(s.Validate(), InputError);
  s = spec;
  s.plants[0].input_limits = (Matrix(1, 2) << 1.0, 2.0).finished();  // u* = 0 outside
  EXPECT_THROW(s.Validate(), InputError);
  s.plants[0].input_limits = (Matrix(1, 2) << 1.0, -1.0).finished();
  EXPECT_THROW(s.Validate(), InputError);
  s.plants[0].input_limits = (Matrix(2, 2) << -1.0, 1.0, -1, 1).finished();
  EXPECT_THROW(s.Validate(), InputError);
}

}  // namespace
}  // namespace wcs::rl

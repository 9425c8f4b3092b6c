// rl::Simulate and rl::Summarise. The key test re-implements the paper-noisy experiment from its
// definition in docs/model.md with its own code (std::mt19937_64, closed-form scalar
// discretisation and LQR, its own baseline allocations) and compares the mean test cost of the two Monte Carlo
// estimates for the equal and control-aware baselines.

#include "wcs/rl/simulate.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/paper_monte_carlo.h"
#include "wcs/common/check.h"
#include "wcs/plants/plant.h"
#include "wcs/policy/baselines.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/presets.h"

namespace wcs::rl {
namespace {

using wcs::testing::Baseline;
using wcs::testing::Estimate;
using wcs::testing::IndependentMonteCarlo;
using wcs::testing::McEstimate;

// ----- Summarise --------------------------------------------------------------------------------

TEST(Summarise, MatchesHandComputedStatisticsAndSkipsDivergedEpisodes) {
  // Kept: {1, 2, 3, 4, 10}: mean 4; deviations -3 -2 -1 0 6, sum of squares 50;
  // std = sqrt(50 / 4) = 3.5355339059327378, SE = std / sqrt(5) = 1.5811388300841898; median 3.
  Vector cost(7);
  cost << 1.0, 2.0, 100.0, 3.0, 4.0, std::numeric_limits<double>::infinity(), 10.0;
  const std::vector<unsigned char> diverged = {0, 0, 1, 0, 0, 1, 0};
  const CostSummary s = Summarise(cost, diverged);
  EXPECT_EQ(s.episodes, 7);
  EXPECT_EQ(s.diverged, 2);
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.std_dev, 3.5355339059327378);
  EXPECT_DOUBLE_EQ(s.std_error, 1.5811388300841898);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
}

TEST(Summarise, MedianOfEvenCountIsMidpointAndNonFiniteCostsCountAsDiverged) {
  // Kept: {5, 1, 4, 2} -> sorted 1 2 4 5, median 3; mean 3; squares 4 1 1 4 = 10, std sqrt(10/3).
  Vector cost(5);
  cost << 5.0, 1.0, std::numeric_limits<double>::quiet_NaN(), 4.0, 2.0;
  const std::vector<unsigned char> diverged(5, 0);
  const CostSummary s = Summarise(cost, diverged);
  EXPECT_EQ(s.diverged, 1);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.std_dev, std::sqrt(10.0 / 3.0));
  EXPECT_DOUBLE_EQ(s.std_error, std::sqrt(10.0 / 3.0) / 2.0);
}

// ----- Determinism --------------------------------------------------------------------------------

SimulationResult RunEpisodes(const System& sys, const policy::AllocationPolicy& pol, int episodes, int threads,
                             std::uint64_t first_episode = 0, int horizon = 40) {
  SimulationOptions o;
  o.episodes = episodes;
  o.horizon = horizon;
  o.seed = 42;
  o.first_episode = first_episode;
  o.threads = threads;
  return Simulate(sys, pol, o);
}

TEST(Simulate, CostsAreBitwiseIdenticalForOneAndTwoThreads) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const policy::ControlAwarePolicy pol(sys.layout());
  constexpr int kN = 600;  // five chunks of 128, the last one partial
  const SimulationResult one = RunEpisodes(sys, pol, kN, 1);
  const SimulationResult two = RunEpisodes(sys, pol, kN, 2);
  ASSERT_EQ(one.cost.size(), kN);
  ASSERT_EQ(two.cost.size(), kN);
  EXPECT_EQ(std::memcmp(one.cost.data(), two.cost.data(), kN * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(one.discounted_cost.data(), two.discounted_cost.data(), kN * sizeof(double)), 0);
  EXPECT_EQ(one.diverged, two.diverged);
  // And the costs are not trivially equal (e.g. all zero).
  EXPECT_GT(one.cost.minCoeff(), 0.0);
  EXPECT_NE(one.cost[0], one.cost[1]);
}

TEST(Simulate, EpisodeResultsDependOnlyOnTheirGlobalIndex) {
  // Episodes 200..327 of a long run equal a run that starts at first_episode = 200.
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const policy::ControlAwarePolicy pol(sys.layout());
  const SimulationResult all = RunEpisodes(sys, pol, 400, 1);
  const SimulationResult part = RunEpisodes(sys, pol, 128, 1, 200);
  for (int e = 0; e < 128; ++e) ASSERT_EQ(part.cost[e], all.cost[200 + e]) << "episode " << 200 + e;
}

TEST(Simulate, RecordedTrajectoryIsConsistentWithTheCostDefinition) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const policy::ControlAwarePolicy pol(sys.layout());
  SimulationOptions o;
  o.episodes = 3;
  o.horizon = 40;
  o.seed = 5;
  o.record_trajectory = true;
  const SimulationResult r = Simulate(sys, pol, o);
  ASSERT_TRUE(r.trajectory.has_value());
  const Trajectory& tr = *r.trajectory;
  double cost = 0.0, discounted = 0.0, g = 1.0;
  for (int t = 0; t < 40; ++t) {
    // r_{t+1} is the squared norm of the state after the allocation of step t.
    EXPECT_NEAR(tr.stage_cost[t], tr.x.col(t + 1).squaredNorm(), 1e-12 * tr.stage_cost[t]);
    // Allocations are feasible and the control-aware rule of the observed state.
    EXPECT_NEAR(tr.p.col(t).sum(), 3.0, 1e-12);
    EXPECT_GE(tr.p.col(t).minCoeff(), 0.0);
    const Vector d = tr.x_obs.col(t).cwiseAbs();
    EXPECT_LT((tr.p.col(t) - 3.0 * d / d.sum()).cwiseAbs().maxCoeff(), 1e-12);
    cost += tr.stage_cost[t];
    discounted += g * tr.stage_cost[t];
    g *= 0.95;
  }
  EXPECT_NEAR(r.cost[0], cost, 1e-12 * cost);
  EXPECT_NEAR(r.discounted_cost[0], discounted, 1e-12 * discounted);  // gamma^(t-1), t = 1..T
  EXPECT_LT(r.discounted_cost[0], r.cost[0]);
}

// The memory estimate SimulateAll checks against the machine (and RLIMIT_AS) before it
// allocates, against the arrays a run really holds: the bytes of every result array, counted
// from the results themselves, plus the per-thread environment of 128 episodes written out by
// hand (n states, m plants, q inputs: 8 x 128 x (4n + 4m + q) bytes).
TEST(SimulationMemoryBytes, CoversTheArraysARunHoldsWithinTwoPercent) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const policy::ControlAwarePolicy a(sys.layout());
  const policy::EqualPolicy b(sys.layout());
  SimulationOptions o;
  o.episodes = 300;
  o.horizon = 60;
  o.threads = 2;
  o.record_trajectory = true;
  const double n = sys.state_dim(), m = sys.m(), q = sys.input_dim();
  ASSERT_EQ(m, 10);  // paper-noisy: ten scalar plants
  const std::vector<SimulationResult> rs = SimulateAll(sys, {&a, &b}, o);
  double held = 0.0;
  for (const SimulationResult& r : rs) {
    held += 8.0 * (r.cost.size() + r.discounted_cost.size()) + static_cast<double>(r.diverged.size());
    ASSERT_TRUE(r.trajectory.has_value());
    const Trajectory& t = *r.trajectory;
    for (const Matrix* x : {&t.x, &t.x_obs, &t.h, &t.h_obs, &t.p, &t.success, &t.u})
      held += 8.0 * static_cast<double>(x->size());
    held += 8.0 * static_cast<double>(t.stage_cost.size());
  }
  const double environments = 2 /* policies */ * 2 /* threads */ * 8.0 * 128 * (4 * n + 4 * m + q);
  const double estimate = SimulationMemoryBytes(sys, 2, o);
  EXPECT_GE(estimate - environments, held) << "the estimate must not undercount the results";
  EXPECT_LE(estimate - environments, 1.02 * held);
  // Without the trajectory: 17 bytes per episode and policy, exactly.
  o.record_trajectory = false;
  EXPECT_DOUBLE_EQ(SimulationMemoryBytes(sys, 2, o) - environments, 2 * 17.0 * 300);
}

// ----- Per-plant breakdown ----------------------------------------------------------------------

// The per-plant costs add up to the mean test cost, the power to p_max (the equal policy spends
// it all), and an episode's delivered share is that of its packets: checked from the trajectory
// of a one-episode run.
TEST(SimulateAll, PerPlantBreakdownAddsUpToTheMeanAndMatchesTheTrajectory) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const policy::EqualPolicy eq(sys.layout());
  SimulationOptions o;
  o.episodes = 300;
  o.horizon = 20;
  o.seed = 4;
  const SimulationResult r = Simulate(sys, eq, o);
  ASSERT_TRUE(r.plants.has_value());
  const CostSummary s = Summarise(r.cost, r.diverged);
  EXPECT_NEAR(r.plants->cost.sum(), s.mean, 1e-12 * s.mean);
  EXPECT_NEAR(r.plants->power.sum(), sys.spec().p_max, 1e-12);
  EXPECT_EQ(r.plants->episodes, 300);
  for (int i = 0; i < sys.m(); ++i) {
    EXPECT_GT(r.plants->delivered[i], 0.0);
    EXPECT_LT(r.plants->delivered[i], 1.0);
    EXPECT_EQ(r.plants->diverged[i], 0);
  }
  o.episodes = 1;
  o.record_trajectory = true;
  const SimulationResult one = Simulate(sys, eq, o);
  for (int i = 0; i < sys.m(); ++i) {
    EXPECT_DOUBLE_EQ(one.plants->delivered[i], one.trajectory->success.row(i).sum() / o.horizon);
    double cost = 0.0;
    for (int t = 1; t <= o.horizon; ++t) {
      const double d = one.trajectory->x(i, t) - sys.plants()[i].x_op[0];
      cost += d * sys.plants()[i].cost_Q(0, 0) * d;
    }
    EXPECT_NEAR(one.plants->cost[i], cost, 1e-12 * cost);
  }
}

// ----- Independent Monte Carlo of the paper-noisy experiment ---------------------------------------


// Round-robin on one channel (channel.channels = 1, equal fading): the simulated mean cost and
// mean log cost agree with an independent Monte Carlo of the schedule within 3 combined SE.
TEST(RoundRobinMonteCarlo, OneChannelRoundRobinAgreesWithIndependentImplementation) {
  constexpr int kPlants = 3, kEpisodes = 10000, kT = 20;
  ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy, kPlants);
  spec.channels = 1;
  spec.p_max = 3.0;  // the generalised preset scales the budget with m; the reference has 3
  const System sys(spec);
  const std::unique_ptr<policy::AllocationPolicy> pol = MakePolicy("round-robin", sys);
  const SimulationResult r = RunEpisodes(sys, *pol, kEpisodes, 2, 0, kT);
  ASSERT_EQ(Summarise(r.cost, r.diverged).diverged, 0);
  const McEstimate got = Estimate(std::vector<double>(r.cost.data(), r.cost.data() + r.cost.size()));
  const McEstimate ref = wcs::testing::IndependentRoundRobinMonteCarlo(kPlants, kEpisodes, kT, 20241217);
  EXPECT_NEAR(got.mean, ref.mean, 3.0 * std::hypot(got.se, ref.se));
  EXPECT_NEAR(got.log_mean, ref.log_mean, 3.0 * std::hypot(got.log_se, ref.log_se));
  std::printf("[ measure  ] round-robin N=1, m=%d: Simulate mean %.2f (SE %.2f)  independent %.2f (SE %.2f): %.2f combined SE\n",
              kPlants, got.mean, got.se, ref.mean, ref.se, (got.mean - ref.mean) / std::hypot(got.se, ref.se));
  // Equal split to all three would break the channel rule: refused as a policy, an error in Step.
  EXPECT_THROW(MakePolicy("equal", sys), InputError);
  Environment env(sys, 2);
  env.Reset(1, 0, 2);
  env.Observe();
  EXPECT_THROW(env.Step(Matrix::Constant(kPlants, 2, 1.0)), std::logic_error);
}

class PaperNoisyMonteCarlo : public ::testing::TestWithParam<Baseline> {};

TEST_P(PaperNoisyMonteCarlo, SimulateMeanCostAgreesWithIndependentImplementation) {
  constexpr int kEpisodes = 10000, kT = 40;
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  std::unique_ptr<policy::AllocationPolicy> pol;
  if (GetParam() == Baseline::kEqual) pol = std::make_unique<policy::EqualPolicy>(sys.layout());
  else pol = std::make_unique<policy::ControlAwarePolicy>(sys.layout());
  const SimulationResult r = RunEpisodes(sys, *pol, kEpisodes, 2, 0, kT);
  const CostSummary s = Summarise(r.cost, r.diverged);
  ASSERT_EQ(s.diverged, 0);
  const McEstimate ref = IndependentMonteCarlo(GetParam(), kEpisodes, kT, 20240607);
  const McEstimate got = Estimate(std::vector<double>(r.cost.data(), r.cost.data() + r.cost.size()));
  ASSERT_DOUBLE_EQ(got.mean, s.mean);
  ASSERT_NEAR(got.se, s.std_error, 1e-9 * s.std_error);
  // Three combined standard errors: a correct pair of implementations fails about 1 in 370 (the
  // seeds are fixed, so the outcome is reproducible). The cost is heavy-tailed under equal
  // allocation (the fastest plants are mean-square unstable at p = 0.3), so the mean of
  // log(cost), whose tails are light, is compared as well. Measured with variants of the
  // independent code, the log-cost check detects the success law evaluated on the observed
  // fading (shift ~0.29 / 0.11 for equal / control-aware, > 10 combined SE), the cost index
  // shifted by one step (r_0 .. r_{T-1}; ~0.16 / 0.06) and process noise added before the step
  // instead of after (~0.30 / 0.23); a controller acting on the observed state shifts it by only
  // ~0.04 (control-aware) and is tested exactly in environment_test.cc instead.
  const double tol = 3.0 * std::hypot(got.se, ref.se);
  const double log_tol = 3.0 * std::hypot(got.log_se, ref.log_se);
  EXPECT_NEAR(got.mean, ref.mean, tol);
  EXPECT_NEAR(got.log_mean, ref.log_mean, log_tol);
  std::printf("[ measure  ] %s: Simulate mean %.1f (SE %.1f, median %.1f)  independent mean %.1f (SE %.1f)  "
              "difference %.2f combined SE\n",
              pol->name().c_str(), got.mean, got.se, s.median, ref.mean, ref.se,
              (got.mean - ref.mean) / std::hypot(got.se, ref.se));
  std::printf("[ measure  ] %s: mean log cost %.4f (SE %.4f) vs independent %.4f (SE %.4f): %.2f combined SE\n",
              pol->name().c_str(), got.log_mean, got.log_se, ref.log_mean, ref.log_se,
              (got.log_mean - ref.log_mean) / std::hypot(got.log_se, ref.log_se));
}

INSTANTIATE_TEST_SUITE_P(Baselines, PaperNoisyMonteCarlo, ::testing::Values(Baseline::kEqual, Baseline::kControlAware),
                         [](const ::testing::TestParamInfo<Baseline>& param_info) {
                           return param_info.param == Baseline::kEqual ? "Equal" : "ControlAware";
                         });

TEST(PaperNoisyMonteCarlo, ControlAwareBeatsEqualAllocation) {
  // The paper's qualitative result for the baselines, on common random numbers.
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const SimulationResult eq = RunEpisodes(sys, policy::EqualPolicy(sys.layout()), 2000, 2);
  const SimulationResult ca = RunEpisodes(sys, policy::ControlAwarePolicy(sys.layout()), 2000, 2);
  const Vector diff = eq.cost - ca.cost;
  const double mean = diff.mean();
  const double se = std::sqrt((diff.array() - mean).square().sum() / (diff.size() - 1) / diff.size());
  EXPECT_GT(mean, 4.0 * se);
}

// ----- Divergence -----------------------------------------------------------------------------------

TEST(Simulate, DivergedEpisodesAreCountedAndKeptOutOfTheStatistics) {
  // alpha = 50 1/s, Ts = 0.1 s: a lost packet multiplies the state by a = e^5 = 148, a delivered
  // one by a - b K = 0.0067 (LQR), so log|x| walks up by 5.0 w.p. 5/7 (p = 0.4, lambda = 1: a
  // packet arrives w.p. p / (lambda + p) = 2/7) and down by 5.0 otherwise, reflected at the
  // noise level; over 100 steps a sizeable fraction (not all) of the episodes crosses the
  // divergence bound 1e100 (e^230). The closed loop is not deadbeat: an earlier plant with
  // alpha = 200 had a - b K = 0 to rounding, so whether a delivered packet reset the state
  // depended on FMA contraction (all 500 episodes diverged with -march=x86-64-v3).
  ScenarioSpec spec;
  spec.p_max = 0.4;
  spec.plants.push_back(PaperPlant("runaway", 50.0));
  const System sys(spec);
  const policy::EqualPolicy pol(sys.layout());
  const SimulationResult r = RunEpisodes(sys, pol, 500, 2, 0, 100);
  const CostSummary s = Summarise(r.cost, r.diverged);
  int flagged = 0;
  for (int e = 0; e < 500; ++e) {
    flagged += r.diverged[e];
    EXPECT_FALSE(std::isnan(r.cost[e])) << "episode " << e;
    if (r.diverged[e]) EXPECT_EQ(r.cost[e], std::numeric_limits<double>::infinity());
    else EXPECT_TRUE(std::isfinite(r.cost[e]));
  }
  EXPECT_GT(s.diverged, 0);
  EXPECT_LT(s.diverged, 500);
  EXPECT_EQ(s.diverged, flagged);
  EXPECT_EQ(s.episodes, 500);
  EXPECT_TRUE(std::isfinite(s.mean));
  EXPECT_TRUE(std::isfinite(s.median));
  EXPECT_TRUE(std::isfinite(s.std_dev));
  EXPECT_TRUE(std::isfinite(s.std_error));
  std::printf("[ measure  ] runaway plant: %d of 500 episodes diverged; kept mean %.3e median %.3e std %.3e\n",
              s.diverged, s.mean, s.median, s.std_dev);
}

// SimulateAll draws each step once and shares the draws (Environment::FollowDraws); each policy's
// result must be exactly what Simulate gives it alone, drawing everything itself. Three systems
// cover the scalar fast path, episodes that diverge under one policy and not another, and the
// general path (a two-state plant, lost packets holding the last input, the controller acting on
// the observation), on one and two threads, with trajectories.
ScenarioSpec MixedSpec() {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy);
  s.plants.resize(3);
  Matrix Ac(2, 2), Bc(2, 1);
  Ac << 0.0, 1.0, 2.0, -0.5;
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
  s.loss_action = LossAction::kHold;
  s.controller_uses_observation = true;
  return s;
}

void ExpectSameResult(const SimulationResult& a, const SimulationResult& b, const std::string& what) {
  ASSERT_EQ(a.cost.size(), b.cost.size()) << what;
  EXPECT_EQ(std::memcmp(a.cost.data(), b.cost.data(), a.cost.size() * sizeof(double)), 0) << what;
  EXPECT_EQ(std::memcmp(a.discounted_cost.data(), b.discounted_cost.data(), a.cost.size() * sizeof(double)), 0) << what;
  EXPECT_EQ(a.diverged, b.diverged) << what;
  ASSERT_EQ(a.trajectory.has_value(), b.trajectory.has_value()) << what;
  if (a.trajectory) {
    EXPECT_EQ(a.trajectory->x, b.trajectory->x) << what;
    EXPECT_EQ(a.trajectory->h_obs, b.trajectory->h_obs) << what;
    EXPECT_EQ(a.trajectory->success, b.trajectory->success) << what;
    EXPECT_EQ(a.trajectory->u, b.trajectory->u) << what;
  }
}

TEST(SimulateAll, EachPolicyGetsExactlyItsOwnSimulation) {
  ScenarioSpec runaway;
  runaway.p_max = 0.4;
  runaway.plants.push_back(PaperPlant("runaway", 50.0));
  runaway.plants.push_back(PaperPlant("calm", 0.5));
  runaway.observation_state_variance = 0.4;
  const std::vector<std::pair<std::string, ScenarioSpec>> specs = {
      {"paper-noisy", PaperScenario(PaperExperiment::kNoisy)}, {"runaway", runaway}, {"mixed", MixedSpec()}};
  for (const auto& [name, spec] : specs) {
    const System sys(spec);
    const policy::EqualPolicy equal(sys.layout());
    const policy::ControlAwarePolicy aware(sys.layout());
    for (int threads : {1, 2}) {
      SimulationOptions o;
      o.episodes = 300;  // three chunks, the last one partial
      o.horizon = 60;
      o.seed = 9;
      o.threads = threads;
      o.record_trajectory = true;
      const std::vector<SimulationResult> all = SimulateAll(sys, {&equal, &aware, &equal}, o);
      ASSERT_EQ(all.size(), 3u);
      const SimulationResult e = Simulate(sys, equal, o), a = Simulate(sys, aware, o);
      const std::string where = name + ", " + std::to_string(threads) + " thread(s)";
      ExpectSameResult(all[0], e, where + ": equal (the leader)");
      ExpectSameResult(all[1], a, where + ": control-aware (a follower)");
      ExpectSameResult(all[2], e, where + ": equal (a follower)");
      // The policies differ, so the shared draws did not make the results equal.
      EXPECT_NE(all[0].cost, all[1].cost) << where;
      if (name == "runaway") {
        EXPECT_NE(all[0].diverged, all[1].diverged) << where;
      }
    }
  }
}

TEST(SimulateAll, AFollowerOutOfStepWithItsLeaderIsAProgrammingError) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  Environment leader(sys, 8), follower(sys, 8);
  follower.FollowDraws(&leader);
  leader.Reset(1, 0, 8);
  follower.Reset(1, 0, 8);
  EXPECT_THROW(follower.Observe(), std::logic_error);  // the leader has not observed yet
  leader.Observe();
  follower.Observe();
  const Matrix p = Matrix::Constant(sys.m(), 8, 0.3);
  EXPECT_THROW(follower.Step(p), std::logic_error);  // the leader has not stepped yet
  leader.Step(p);
  follower.Step(p);
  follower.Reset(1, 8, 8);  // other episodes
  EXPECT_THROW(follower.Observe(), std::logic_error);
}

TEST(Simulate, RejectsBadOptions) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  const policy::EqualPolicy pol(sys.layout());
  SimulationOptions o;
  o.episodes = 0;
  EXPECT_THROW(Simulate(sys, pol, o), wcs::InputError);
  o = SimulationOptions{};
  o.horizon = 0;
  EXPECT_THROW(Simulate(sys, pol, o), wcs::InputError);
  o = SimulationOptions{};
  o.threads = 0;
  EXPECT_THROW(Simulate(sys, pol, o), wcs::InputError);
}

}  // namespace
}  // namespace wcs::rl

// rl::VectorEnv against rl::Simulate: driven by the same policy, the vector environment must give
// exactly the episodes of the simulator (same draws, same states, same costs), for any thread
// count, across its automatic restarts, in linear and in nonlinear (CVODE) mode.

#include "wcs/rl/vector_env.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/policy/baselines.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/simulate.h"

namespace wcs::rl {
namespace {

struct Buffers {
  Buffers(const System& s, int N)
      : x_obs(s.state_dim(), N), h_obs(s.m(), N), x(s.state_dim(), N), h(s.m(), N), success(s.m(), N),
        u(s.input_dim(), N), final_x(s.state_dim(), N), reward(N), episode(N), terminated(new bool[N]),
        truncated(new bool[N]) {}
  Matrix x_obs, h_obs, x, h, success, u, final_x;
  Vector reward;
  std::vector<std::int64_t> episode;
  std::unique_ptr<bool[]> terminated, truncated;
  VectorEnvOutput Out() {
    VectorEnvOutput o;
    o.x_obs = x_obs.data();
    o.h_obs = h_obs.data();
    o.x = x.data();
    o.h = h.data();
    o.success = success.data();
    o.u = u.data();
    o.final_x = final_x.data();
    o.reward = reward.data();
    o.episode = episode.data();
    o.terminated = terminated.get();
    o.truncated = truncated.get();
    return o;
  }
};

// Drives `env` for `rounds` horizons with `policy` and returns each round's per-environment sum
// of stage costs (minus the rewards).
std::vector<Vector> Drive(VectorEnv& env, const policy::AllocationPolicy& policy, int rounds, Buffers& b) {
  const System& sys = env.system();
  const int N = env.num_envs();
  Matrix p(sys.m(), N);
  std::vector<Vector> costs;
  env.Reset(nullptr, b.Out());
  for (int r = 0; r < rounds; ++r) {
    Vector cost = Vector::Zero(N);
    for (int t = 0; t < env.horizon(); ++t) {
      policy.Allocate(policy::Observation(b.x_obs, b.h_obs, env.step(), env.first_episode(), env.seed()), p);
      const bool truncated = env.Step(p.data(), b.Out());
      cost -= b.reward;
      EXPECT_EQ(truncated, t + 1 == env.horizon());
      EXPECT_EQ(b.truncated[0], t + 1 == env.horizon());
    }
    costs.push_back(cost);
  }
  return costs;
}

void ExpectSameAsSimulate(const ScenarioSpec& spec, int N, int T, int threads) {
  const System sys(spec);
  const policy::ControlAwarePolicy policy(sys.layout());
  VectorEnv env(sys, {N, 7, T, threads});
  Buffers b(sys, N);
  const std::vector<Vector> costs = Drive(env, policy, 2, b);
  // Round r of the vector environment is episodes r N .. r N + N - 1 of the seed.
  for (int r = 0; r < 2; ++r) {
    SimulationOptions so;
    so.episodes = N;
    so.horizon = T;
    so.seed = 7;
    so.first_episode = static_cast<std::uint64_t>(r) * N;
    const SimulationResult sim = Simulate(sys, policy, so);
    for (int e = 0; e < N; ++e) ASSERT_EQ(costs[r][e], sim.cost[e]) << "round " << r << ", environment " << e;
  }
  EXPECT_EQ(b.episode[0], 2 * N);  // after the second restart: round 2 starts at 2N
  EXPECT_EQ(env.first_episode(), static_cast<std::uint64_t>(2 * N));
}

TEST(VectorEnv, GivesExactlyTheEpisodesOfSimulateInLinearModeForAnyThreadCount) {
  const ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy);
  ExpectSameAsSimulate(spec, 300, 12, 1);  // three blocks, the last one short
  ExpectSameAsSimulate(spec, 300, 12, 2);
}

TEST(VectorEnv, GivesExactlyTheEpisodesOfSimulateInNonlinearMode) {
  // CVODE integrates a block of environments as one system, so this holds only because the
  // blocks are the simulator's chunks.
  ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy, 3);
  spec.dynamics = Dynamics::kNonlinear;
  ExpectSameAsSimulate(spec, 130, 5, 2);
}

TEST(VectorEnv, FinalObservationAtTruncationIsTheStateAtTheHorizon) {
  const System sys(PaperScenario(PaperExperiment::kClean));
  const policy::EqualPolicy policy(sys.layout());
  const int N = 5, T = 6;
  VectorEnv env(sys, {N, 3, T, 1});
  Buffers b(sys, N);
  Drive(env, policy, 1, b);
  SimulationOptions so;
  so.episodes = N;
  so.horizon = T;
  so.seed = 3;
  so.record_trajectory = true;
  const SimulationResult sim = Simulate(sys, policy, so);
  EXPECT_EQ(b.final_x.col(0), sim.trajectory->x.col(T));
  // After the restart the observation belongs to episode N, whose x_0 differs.
  EXPECT_NE(b.x.col(0), sim.trajectory->x.col(0));
  EXPECT_EQ(b.episode[0], N);
}

TEST(VectorEnv, ResetWithASeedRestartsAtEpisodeZero) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));
  VectorEnv env(sys, {4, 1, 3, 1});
  Buffers b(sys, 4);
  env.Reset(nullptr, b.Out());
  const Matrix first = b.x;
  env.Reset(nullptr, b.Out());  // the next four episodes
  EXPECT_EQ(b.episode[0], 4);
  EXPECT_NE(b.x, first);
  const std::uint64_t seed = 1;
  env.Reset(&seed, b.Out());
  EXPECT_EQ(b.episode[0], 0);
  EXPECT_EQ(b.x, first);
}

TEST(VectorEnv, RejectsAllocationsThatBreakTheBudgetNamingTheEnvironment) {
  const System sys(PaperScenario(PaperExperiment::kNoisy));  // p_max 3, m 10
  VectorEnv env(sys, {3, 1, 4, 1});
  Buffers b(sys, 3);
  env.Reset(nullptr, b.Out());
  Matrix p = Matrix::Constant(10, 3, 0.3);
  EXPECT_NO_THROW(env.CheckAllocation(p.data()));
  p(4, 2) = 0.31;  // sum 3.01 in environment 2
  try {
    env.Step(p.data(), b.Out());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key_path(), "actions[2]");
    EXPECT_NE(std::string(e.what()).find("got a sum of 3.0"), std::string::npos) << e.what();
  }
  EXPECT_EQ(env.step(), 0);  // nothing was stepped
  p(4, 2) = 0.3;
  p(0, 1) = -1e-3;
  EXPECT_THROW(env.CheckAllocation(p.data()), InputError);
  p(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(env.CheckAllocation(p.data()), InputError);
  EXPECT_THROW(VectorEnv(sys, {0, 1, 4, 1}), InputError);
  EXPECT_THROW(VectorEnv(sys, {2, 1, 0, 1}), InputError);
}

}  // namespace
}  // namespace wcs::rl

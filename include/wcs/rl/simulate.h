#pragma once
// Closed-loop simulation of a scenario under a fixed allocation policy, batched and threaded.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "wcs/policy/policy.h"
#include "wcs/rl/environment.h"

namespace wcs::rl {

struct SimulationOptions {
  int episodes = 1000;
  int horizon = 40;               ///< T: stage costs r_1..r_T are summed
  std::uint64_t seed = 1;
  std::uint64_t first_episode = 0;
  int threads = 1;                ///< results are identical for any value
  bool record_trajectory = false; ///< keep the first episode's trajectory
  bool per_plant = true;          ///< fill SimulationResult::plants (costs a few % of the run)
  /// Called (may be empty) after every finished chunk of episodes with the number of episodes
  /// finished so far, from the worker threads one at a time: a progress display. The results do
  /// not depend on it.
  std::function<void(int episodes_done)> progress;
};

/// Per-plant breakdown of a simulation, m entries each. Sums over the episodes that did not
/// diverge (all T steps of each), except `diverged`.
struct PlantBreakdown {
  Vector cost;       ///< mean over those episodes of sum_{t=1}^T (x_i - x*_i)' Q_i (x_i - x*_i): plant i's part of the mean test cost
  Vector delivered;  ///< share of plant i's T packets per episode that arrived
  Vector power;      ///< mean power p_i per step
  std::vector<int> diverged;  ///< episodes that diverged with plant i's state non-finite or beyond the bound (or its cost non-finite) at that step
  int episodes = 0;  ///< the episodes the sums are over
};

/// One episode's full trajectory, step k = 0..T-1 (states also at k = T).
struct Trajectory {
  Matrix x;        ///< state_dim x (T + 1): x_0 .. x_T
  Matrix x_obs;    ///< state_dim x T
  Matrix h;        ///< m x T
  Matrix h_obs;    ///< m x T
  Matrix p;        ///< m x T
  Matrix success;  ///< m x T, 1 = packet arrived
  Matrix u;        ///< input_dim x T, inputs applied
  Vector stage_cost;  ///< T: r_1 .. r_T
};

/// Actuator saturation over a simulation (scenarios with input_limits): input entries of plants
/// with limits that were applied while their episode was live, and how many of them were clipped.
struct SaturationCount {
  long long clipped = 0;
  long long applied = 0;
  double fraction() const { return applied > 0 ? static_cast<double>(clipped) / static_cast<double>(applied) : 0.0; }
};

struct SimulationResult {
  Vector cost;             ///< per episode: sum_{t=1}^T r_t (undiscounted, the test cost)
  Vector discounted_cost;  ///< per episode: sum_{t=1}^T gamma^{t-1} r_t (the training cost)
  Vector power;            ///< per episode: (1/T) sum_{t=1}^T sum_i p_i,t, the average power per step
  std::vector<unsigned char> diverged;  ///< per episode
  std::optional<Trajectory> trajectory; ///< episode first_episode, if recorded
  plants::IntegratorStats integrator;   ///< summed over threads (nonlinear mode)
  std::optional<PlantBreakdown> plants; ///< if options.per_plant
  std::optional<SaturationCount> saturation;  ///< if some plant has input_limits
};

/// Runs `options.episodes` episodes of `options.horizon` steps under `policy`. Episodes are cut
/// into fixed chunks that threads take in any order; each episode's numbers depend only on
/// (seed, episode), so the result is the same for any thread count.
SimulationResult Simulate(const System& system, const policy::AllocationPolicy& policy,
                          const SimulationOptions& options);

/// Simulate for several policies on the same episodes at once: result k is exactly
/// Simulate(system, *policies[k], options), but each step's random draws are made once and shared
/// (the policies see common random numbers either way).
std::vector<SimulationResult> SimulateAll(const System& system, const std::vector<const policy::AllocationPolicy*>& policies,
                                          const SimulationOptions& options);

/// The memory SimulateAll(system, num_policies policies, options) checks before it allocates
/// (docs/reliability.md): per policy 17 bytes per episode (cost, discounted cost, diverged flag),
/// the recorded trajectory when options.record_trajectory (8 (T + 1) (2 n + 4 m + q + 1) bytes,
/// n the state, m the plants, q the inputs), and per thread one environment of 128 episodes
/// (8 x 128 (4 n + 4 m + q) bytes). The large arrays only, not the whole process.
double SimulationMemoryBytes(const System& system, int num_policies, const SimulationOptions& options);

/// Mean, standard error and median of per-episode costs, over the episodes that did not diverge.
struct CostSummary {
  int episodes = 0;   ///< all episodes
  int diverged = 0;   ///< excluded from the statistics below
  double mean = 0.0;
  double std_dev = 0.0;
  double std_error = 0.0;
  double median = 0.0;
};
CostSummary Summarise(const Vector& cost, const std::vector<unsigned char>& diverged);

}  // namespace wcs::rl

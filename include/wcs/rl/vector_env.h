#pragma once
// A batch of N environments stepped together with automatic reset at the horizon: the
// Gymnasium-style vector environment behind the Python package (docs/python.md), usable from C++
// as well. Environment e of the batch runs global episodes e, N + e, 2N + e, ... of the seed, so
// its first N episodes are exactly those of rl::Simulate with the same seed (same draws, same
// states) when the same allocations are applied, for any number of threads.

#include <cstdint>
#include <vector>

#include "wcs/rl/environment.h"

namespace wcs::rl {

struct VectorEnvOptions {
  int num_envs = 1;
  std::uint64_t seed = 1;
  int horizon = 40;  ///< T: episodes truncate after T steps and restart
  int threads = 1;   ///< results are identical for any value
};

/// Where one step (or reset) writes its results: caller-owned buffers, column-major with one
/// column per environment (so a C-ordered NumPy array of shape (N, d) is a d x N block here).
/// Null pointers are not written (the reset fills only the observation and its truth).
struct VectorEnvOutput {
  double* x_obs = nullptr;     ///< state_dim x N: observed states of the next decision
  double* h_obs = nullptr;     ///< m x N: observed fading of the next decision
  double* x = nullptr;         ///< state_dim x N: true states behind x_obs
  double* h = nullptr;         ///< m x N: true fading behind h_obs
  double* reward = nullptr;    ///< N: minus the stage cost r_{t+1} of the transition (-inf once diverged)
  bool* terminated = nullptr;  ///< N: the episode diverged (its state is no longer stepped)
  bool* truncated = nullptr;   ///< N: the episode reached the horizon and was restarted
  double* success = nullptr;   ///< m x N: 1 where the transition's packet arrived
  double* u = nullptr;         ///< input_dim x N: inputs the plants applied in the transition
  std::int64_t* episode = nullptr;  ///< N: global episode index behind x_obs (after any restart)
  /// Written only when the step truncated (the episodes restarted): the observation and the true
  /// state and fading at t = T of the episodes that ended.
  double* final_x_obs = nullptr;
  double* final_h_obs = nullptr;
  double* final_x = nullptr;
  double* final_h = nullptr;
};

class VectorEnv {
 public:
  /// `system` must outlive the VectorEnv. Throws wcs::InputError for non-positive sizes.
  VectorEnv(const System& system, const VectorEnvOptions& options);

  /// Starts N new episodes. With `new_seed`, the seed becomes *new_seed and the episodes are
  /// 0..N-1 of it; without, the next N episodes of the current seed (the first Reset: 0..N-1).
  /// Writes the first observation (and its truth) into `out`.
  void Reset(const std::uint64_t* new_seed, const VectorEnvOutput& out);

  /// Applies `p` (m x N, column-major: p[e * m + i] is plant i's power in environment e) to
  /// every environment and advances one sample period. Every column must be finite, >= 0 and sum
  /// to at most the budget (CheckAllocation with rel_tol). When the step reaches the horizon, every episode
  /// ends (truncated), the final observation is written and N new episodes start (as Reset(nullptr)).
  /// Returns true when it truncated.
  bool Step(const double* p, const VectorEnvOutput& out, double rel_tol = 1e-9);

  /// Throws wcs::InputError "actions[e]: ..." naming the first environment whose column of `p`
  /// is not finite, has a negative entry or sums to more than p_max (1 + rel_tol). The default
  /// tolerance is for sums of doubles; a caller whose powers were float32 passes a wider one.
  void CheckAllocation(const double* p, double rel_tol = 1e-9) const;

  int num_envs() const { return options_.num_envs; }
  int horizon() const { return options_.horizon; }
  int threads() const { return options_.threads; }
  std::uint64_t seed() const { return seed_; }
  /// t of the current observation, 0..T-1.
  int step() const { return t_; }
  /// Global index of environment 0's current episode (environment e runs first_episode() + e).
  std::uint64_t first_episode() const { return first_; }
  const System& system() const { return sys_; }
  /// Integrator statistics of all blocks (nonlinear mode).
  plants::IntegratorStats integrator_stats() const;

 private:
  const System& sys_;
  VectorEnvOptions options_;
  std::uint64_t seed_ = 0;
  std::uint64_t first_ = 0;
  std::uint64_t next_first_ = 0;
  int t_ = 0;
  bool started_ = false;
  // The environments are cut into blocks of kBlock (the last one shorter), one Environment
  // each, stepped in parallel by `threads` threads. The blocks never depend on the thread count:
  // the draws of an episode depend only on (seed, episode, step), and in nonlinear mode CVODE
  // integrates a block as one system, as rl::Simulate integrates its chunks of the same size.
  static constexpr int kBlock = 128;
  std::vector<Environment> envs_;
  template <class F>
  void ForEachBlock(const F& f);
  void WriteObservation(int block, const VectorEnvOutput& out, bool final) const;
};

}  // namespace wcs::rl

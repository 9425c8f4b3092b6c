#pragma once
// An independent Monte Carlo of the paper-noisy experiment, written from its definition in
// docs/model.md with its own code (std::mt19937_64, closed-form scalar discretisation and LQR, its
// own baseline allocations), shared by the library test (rl::Simulate) and the CLI test
// (wcs simulate scenarios/paper-noisy.yaml).

#include <cstdint>
#include <vector>

namespace wcs::testing {

enum class Baseline { kEqual, kControlAware };

struct McEstimate {
  double mean, se;          ///< of the episode cost sum_{t=1}^T r_t
  double log_mean, log_se;  ///< of log(cost): light-tailed, so a sharper check of the same law
};

McEstimate Estimate(const std::vector<double>& cost);

/// The definition of docs/model.md for paper-noisy, re-implemented: stage cost r_t = sum_i x_i^2 of
/// the state after the allocation of step t-1, t = 1..T; the controller uses the true state; the
/// allocation uses x_obs = x + N(0, 0.4) (and h_obs = h + N(0, 0.4), unused by both baselines);
/// success with probability 1 - exp(-h p) with the true h; a lost packet applies u = 0; process
/// noise N(0, 1) is added after the step; x0 ~ N(0, 1).
McEstimate IndependentMonteCarlo(Baseline baseline, int episodes, int T, std::uint64_t seed);

/// The same model (paper-noisy constants: p_max = 3, Ts = 0.1, observation noise 0.4, Exp(1)
/// fading for every plant) with m plants, alpha = linspace(0.5, 2.0, m), and one channel
/// scheduled round-robin: at step t (0-based) plant t mod m gets all of p_max, the others nothing
/// (their packets are lost, u = 0).
McEstimate IndependentRoundRobinMonteCarlo(int m, int episodes, int T, std::uint64_t seed);

}  // namespace wcs::testing

#pragma once
// Result files and reports of simulations and evaluations (per-episode CSV, trajectory CSV, the
// JSON summaries and the terminal tables) and of the discretisation.

#include <string>

#include "wcs/rl/environment.h"
#include "wcs/rl/evaluate.h"

namespace wcs::formats {

/// eval.csv: one row per test episode and policy (episode, policy, cost, discounted_cost, diverged).
std::string EvaluationCsv(const rl::Evaluation& ev);
/// The statistics as JSON: per policy mean, std_error, median, diverged, ratio to the reference
/// policy `ratio_to` (by name, if present) and the win rate of the first policy against it.
std::string EvaluationJson(const rl::Evaluation& ev, const std::string& ratio_to);
/// A small table for the terminal.
std::string EvaluationTable(const rl::Evaluation& ev, const std::string& ratio_to);

/// wcs simulate's statistics as JSON: one object per policy (policy, episodes, horizon, seed,
/// mean, std_error, median, std_dev, diverged); an array of them for several policies.
std::string SimulationJson(const rl::Evaluation& ev);
/// wcs simulate's table for the terminal: a line on the scenario, one row per policy.
std::string SimulationTable(const rl::System& system, const rl::Evaluation& ev);
/// costs.csv: one row per episode, for every policy its cost, discounted cost and diverged flag.
std::string CostsCsv(const rl::Evaluation& ev);

/// Wide CSV of one episode: one row per step k = 0..T; for every plant its state (and observed
/// state) components, fading, observed fading, power, packet outcome and applied input, and the
/// stage cost r_k. The row of k = T holds the final state only.
std::string TrajectoryCsv(const rl::System& system, const rl::Trajectory& tr);

/// wcs discretise --json: one line, {"sample_period", "plants": [{"name", "model", "x_star",
/// "u_star", "Ac", "Bc", "A", "B", "K"}]}, matrices as arrays of rows (x_star: n, u_star: q,
/// Ac, A: n x n, Bc, B: n x q, K: q x n); non-finite numbers null.
std::string DiscretisationJson(const rl::System& system);
/// wcs discretise's report: the scenario line, then per plant its model and Ac, Bc, A, B, K.
std::string DiscretisationText(const rl::System& system);

}  // namespace wcs::formats

#pragma once
// Result files and reports of simulations and evaluations (per-episode CSV, trajectory CSV, the
// JSON summaries and the terminal tables) and of the discretisation.

#include <cstdint>
#include <string>
#include <vector>

#include "wcs/rl/environment.h"
#include "wcs/rl/evaluate.h"

namespace wcs::formats {

/// eval.csv: one row per test episode and policy (episode, policy, cost, discounted_cost, diverged).
std::string EvaluationCsv(const rl::Evaluation& ev);
/// The statistics as JSON (docs/statistics.md): {"episodes", "horizon", "seed", "compared",
/// "ratio_to", "interval": {"method", "level", "resamples", "seed", "reference"}, "policies": [...]}
/// with per policy mean, std_error, median, std_dev, diverged, finite_episodes, ratio to
/// `ratio_to` (by name, if present), the win rate of the first policy against it, and the
/// statistics of ev.statistics: mean_ci, quantile_90, quantile_99, mean_log_cost,
/// worst_1pct_share, paired {reference, pairs, difference, difference_ci, ratio, ratio_ci,
/// win_rate}, plants [{plant, mean_cost, delivered, power, diverged}].
std::string EvaluationJson(const rl::Evaluation& ev, const std::string& ratio_to);
/// A table for the terminal: columns as wide as their headers and cells, never cut.
std::string EvaluationTable(const rl::Evaluation& ev, const std::string& ratio_to);
/// The paired comparisons against the reference: one row per policy (ratio of means, its
/// interval, mean difference, its interval, win rate against the reference, pairs).
std::string PairedTable(const rl::Evaluation& ev);
/// One row per plant: every policy's mean cost, delivered share, power and diverged episodes of
/// that plant; empty when the simulation kept no breakdown.
std::string PlantBreakdownTable(const rl::Evaluation& ev);
/// Policy k's breakdown as a JSON array [{plant, mean_cost, delivered, power, diverged}].
std::string PlantBreakdownJson(const rl::Evaluation& ev, std::size_t k);

/// wcs simulate's statistics as JSON, the same shape as EvaluationJson's: {"episodes", "horizon",
/// "seed", "interval", "policies": [...]}, per policy policy, episodes, horizon, seed, mean,
/// std_error, median, std_dev, diverged and the statistics fields of EvaluationJson.
std::string SimulationJson(const rl::Evaluation& ev);
/// wcs simulate's table for the terminal: a line on the scenario, one row per policy, the paired
/// table for several policies, the line on the intervals.
std::string SimulationTable(const rl::System& system, const rl::Evaluation& ev);
/// costs.csv: one row per episode, for every policy its cost, discounted cost and diverged flag.
std::string CostsCsv(const rl::Evaluation& ev);

/// The trajectory CSV of every command (simulate, evaluate, reproduce; docs/simulation.md): one
/// row per episode and step k = 0..T, columns
///   episode, step, time (k Ts),
///   per plant: its state components, its observed state components, h, h_obs, p, success
///   (1 = the packet arrived), its applied input components,
///   stage_cost (r_k on row k: the cost of x_k; empty at k = 0).
/// The row of k = T holds the final state only (the other cells empty). Columns PLANT.x0..,
/// PLANT.x_obs0.., PLANT.u0..; an expression plant's are named by its states: and inputs:
/// (PLANT.NAME, PLANT.NAME_obs, PLANT.INPUT) unless a name would repeat a column of the plant.
/// Several episodes fit in one file: the header once, then each episode's rows.
std::string TrajectoryCsvHeader(const rl::System& system);
/// The T + 1 rows of one episode (number `episode` in the first column), without the header.
std::string TrajectoryCsvRows(const rl::System& system, const rl::Trajectory& tr, std::uint64_t episode);
/// The header and the rows of one episode.
std::string TrajectoryCsv(const rl::System& system, const rl::Trajectory& tr, std::uint64_t episode = 0);
/// The trajectory columns of a plant's state components (PLANT.x0, or PLANT.NAME), for figures.
std::vector<std::string> TrajectoryStateColumns(const rl::PlantModel& pm);

/// wcs discretise --json: one line, {"sample_period", "plants": [{"name", "model", "states",
/// "inputs" (the trajectory column names of TrajectoryCsv), "x_star",
/// "u_star", "Ac", "Bc", "A", "B", "K"}]}, matrices as arrays of rows (x_star: n, u_star: q,
/// Ac, A: n x n, Bc, B: n x q, K: q x n); non-finite numbers null.
std::string DiscretisationJson(const rl::System& system);
/// wcs discretise's report: the scenario line, then per plant its model and Ac, Bc, A, B, K.
std::string DiscretisationText(const rl::System& system);

}  // namespace wcs::formats

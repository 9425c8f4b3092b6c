#pragma once
// Result files and reports of simulations and evaluations: per-episode CSV, trajectory CSV, the
// JSON summaries and the terminal tables.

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

}  // namespace wcs::formats

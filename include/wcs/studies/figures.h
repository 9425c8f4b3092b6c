#pragma once
// PNG figures through gnuplot, matching the paper's (Figs. 3-10). Each figure is a gnuplot
// script plus the CSV it reads, both kept in the run directory so a figure can be restyled and
// redrawn by hand (`gnuplot DIR/fig-NAME.gp`).

#include <string>
#include <vector>

namespace wcs::studies {

/// True when a `gnuplot` with the pngcairo terminal is on the PATH.
bool GnuplotAvailable();

/// Writes `dir/NAME.gp` and runs gnuplot on it from `dir`, producing `dir/NAME.png`. A figure
/// that gnuplot cannot draw (degenerate data: every episode diverged, one point, no finite
/// value) is a warning on stderr, not a failure: the results are written already. Returns
/// false then (dir/NAME.gp.log holds gnuplot's message).
bool RunGnuplot(const std::string& dir, const std::string& name, const std::string& script);

/// Training cost per iteration with a moving average (Figs. 3, 7), from training-curve.csv
/// (iteration, batch mean, moving average over `window` iterations).
std::string TrainingCurveScript(const std::string& title, int window);
/// One test episode: states, fading and power per plant in three panels (Figs. 4, 8), from the
/// rows of episode `episode` of a trajectory CSV (formats::TrajectoryCsv) of the plants named in
/// `plants`, `state_columns[i]` the column of plant i's plotted state (its first component).
std::string EpisodeScript(const std::string& trajectory_csv, const std::vector<std::string>& plants,
                          const std::vector<std::string>& state_columns, unsigned long long episode, const std::string& title);
/// The states (columns `state_columns`) of episode `episode` under each policy, one panel per
/// policy (Fig. 9), from one trajectory CSV per policy.
std::string StatesByPolicyScript(const std::vector<std::string>& trajectory_csvs, const std::vector<std::string>& titles,
                                 const std::vector<std::string>& state_columns, unsigned long long episode);
/// Power given to plant 1 over a grid of its state and fading (Fig. 5), from slice.csv
/// (columns x, h, p).
std::string PolicySliceScript(const std::string& title);
/// Test comparison: cost of each test episode under each policy (Figs. 6, 10), from
/// eval-wide.csv (episode, then one column per policy).
std::string TestComparisonScript(const std::vector<std::string>& policies, int episodes_shown, const std::string& title);

}  // namespace wcs::studies

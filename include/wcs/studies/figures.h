#pragma once
// PNG figures through gnuplot, matching the paper's (Figs. 3-10). Each figure is a gnuplot
// script plus the CSV it reads, both kept in the run directory so a figure can be restyled and
// redrawn by hand (`gnuplot DIR/fig-NAME.gp`).

#include <string>
#include <utility>
#include <vector>

namespace wcs::studies {

/// The qualitative palette of every figure: 24 colours ("#rrggbb"), Tableau 10 first, then 14
/// picked greedily for the largest smallest CIELAB distance to the colours before them, over
/// colours of lightness 25..80 (visible on white). Every pair is at least 25 CIELAB units apart.
const std::vector<std::string>& Palette();

/// Line style of series i (a plant, a sweep series, a noise scale), the same in every figure:
/// colour Palette()[i % 24] with dash pattern 1 + i / 24 (solid for the first 24, then dashed,
/// dotted, ...: 120 distinct styles), as gnuplot `lc rgb '#rrggbb' dt D`.
std::string SeriesColour(std::size_t i);
std::string SeriesStyle(std::size_t i);

/// One colour per policy of a run, by name so that a policy keeps its colour between runs:
/// equal, control-aware and myopic-optimal have Palette()[0..2]; every other name takes the first
/// palette entry no earlier name of `names` took, in order. names[k] gets result[k].
std::vector<std::string> PolicyColours(const std::vector<std::string>& names);

/// Labelled ticks of a log axis over [lo, hi] (0 < lo < hi), ascending, all inside it, at least
/// three: over 8 decades every k-th power of ten (k = ceil(decades / 8), at most 9 labels); 3 to 8
/// decades every power of ten; 1 to 3 decades 1, 2 and 5 times each power (1..12: 1, 2, 5, 10);
/// under a decade the multiples of the largest step s x 10^e (s = 5, 2, 1) giving three or more
/// (0.9..1.1: 0.9, 1, 1.1; 120..180: 120, 140, 160, 180). Empty when lo, hi do not make a range.
std::vector<double> LogTicks(double lo, double hi);

/// gnuplot commands for a log axis ("x" or "y") over [lo, hi] labelled at LogTicks(lo, hi):
/// `set logscale`, `set AXIStics (...)` with '%g' labels and minor ticks.
std::string LogAxisCommands(const std::string& axis, double lo, double hi);

/// gnuplot margins (`set lmargin at screen ...` and the other three) of panel (row, col) of a
/// rows x cols grid filling the screen box [left, right] x [bottom, top] with gaps hgap between
/// columns and vgap between rows: equal panels whose axes line up.
std::string PanelMargins(int row, int col, int rows, int cols, double left, double right, double bottom, double top,
                         double hgap, double vgap);

/// True when a `gnuplot` with the pngcairo terminal is on the PATH (asked once per process: a
/// shell and a gnuplot, 30-60 ms, that every figure-drawing step used to repeat).
bool GnuplotAvailable();

/// Writes `dir/NAME.gp` and runs gnuplot on it from `dir`, producing `dir/NAME.png`. A figure
/// that gnuplot cannot draw (degenerate data: every episode diverged, one point, no finite
/// value) is a warning on stderr, not a failure: the results are written already. Returns
/// false then (dir/NAME.gp.log holds gnuplot's message).
bool RunGnuplot(const std::string& dir, const std::string& name, const std::string& script);

/// Several figures of one folder drawn by one gnuplot process: Add() writes `dir/NAME.gp` (as
/// RunGnuplot does), Draw() runs them in the order added, each followed by `reset session`, which
/// gives each PNG byte for byte what a gnuplot of its own draws (one process instead of one per
/// figure: 0.64 against 1.41 s for reproduce's eight figures). If that gnuplot fails, every figure
/// is drawn again on its own by RunGnuplot, so a figure gnuplot cannot draw is the same warning
/// and `NAME.gp.log` as before and the others are drawn. Draw() returns "NAME.png" of each figure
/// drawn, in the order added.
class GnuplotBatch {
 public:
  explicit GnuplotBatch(std::string dir) : dir_(std::move(dir)) {}
  void Add(const std::string& name, const std::string& script);
  std::vector<std::string> Draw();

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> figures_;  // name, script
};

/// Training cost per iteration with a moving average (Figs. 3, 7), from training-curve.csv
/// (iteration, batch mean, moving average over `window` iterations).
std::string TrainingCurveScript(const std::string& title, int window);
/// One test episode: states, fading and power per plant in three aligned panels (Figs. 4, 8), from
/// the rows of episode `episode` of a trajectory CSV (formats::TrajectoryCsv) of the plants named
/// in `plants`, `state_columns[i]` the column of plant i's plotted state (its first component);
/// plant i in SeriesStyle(i), the plants' key once, right of the panels.
std::string EpisodeScript(const std::string& trajectory_csv, const std::vector<std::string>& plants,
                          const std::vector<std::string>& state_columns, unsigned long long episode, const std::string& title);
/// The states (columns `state_columns`, of the plants named in `plants`) of episode `episode`
/// under each policy, one aligned panel per policy (Fig. 9), from one trajectory CSV per policy;
/// plant i in SeriesStyle(i), the key once.
std::string StatesByPolicyScript(const std::vector<std::string>& trajectory_csvs, const std::vector<std::string>& titles,
                                 const std::vector<std::string>& plants, const std::vector<std::string>& state_columns,
                                 unsigned long long episode);
/// Power given to plant 1 over a grid of its state and fading (Fig. 5), from slice.csv
/// (columns x, h, p).
std::string PolicySliceScript(const std::string& title);
/// Test comparison: cost of each test episode under each policy (Figs. 6, 10), from
/// eval-wide.csv (episode, then one column per policy).
std::string TestComparisonScript(const std::vector<std::string>& policies, int episodes_shown, const std::string& title);

}  // namespace wcs::studies

#pragma once
// The figures and the report of a simulate or evaluate run (docs/statistics.md): gnuplot figures
// of the cost distributions, the paired ratios and the per-plant breakdown, and report.html, one
// self-contained file (figures embedded as data URIs, no network access) with the command line,
// seed, version, timing, the statistics tables, the figures and the resolved scenario.

#include <string>
#include <utility>
#include <vector>

#include "wcs/rl/evaluate.h"
#include "wcs/studies/simulation.h"
#include "wcs/studies/training.h"

namespace wcs::studies {

/// How a run was started, for its report.
struct RunInfo {
  std::string command;       ///< "simulate", "evaluate"
  std::string command_line;  ///< as typed (arguments joined with spaces)
  double seconds = 0.0;      ///< wall time of the evaluation
};

/// What a command adds to its report beyond the evaluation (wcs reproduce: its training).
struct ReportExtras {
  /// Further rows of the report's run table (label, text).
  std::vector<std::pair<std::string, std::string>> details;
  /// PNG figures already drawn into the run's folder, embedded after the report's own.
  std::vector<std::string> figures;
};

/// Writes into `dir` the figure data (fig-costs.csv, fig-paired.csv, fig-plants.csv,
/// fig-trajectory-E.csv per episode of `episodes`), and, when `figures` and gnuplot is available,
/// the figures fig-cost-distribution.png (ECDF of the episode costs per policy on a log axis),
/// fig-paired-ratio.png (ratio of means to the reference with its interval), fig-per-plant.png
/// (mean cost and delivered share per plant) and fig-trajectory-E.png per chosen episode E (state
/// deviation, power and fading of every plant, one column per policy); then report.html. Every
/// figure gives policy k the colour PolicyColours(names)[k] and plant i SeriesStyle(i)
/// (studies/figures.h). `extras` adds rows to the run table and embeds figures already drawn
/// into `dir` after the report's own (wcs reproduce: its training). Returns the names of the
/// figures drawn.
std::vector<std::string> WriteRunReport(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                                        const RunInfo& info, bool figures,
                                        const std::vector<EpisodeTrajectories>& episodes = {},
                                        const ReportExtras& extras = {});

/// The figures and report of a training run (wcs train, unless --no-figures): evaluates the
/// trained policy and the built-in policies (equal, control-aware, myopic-optimal) on the measure
/// of the training cost (mean discounted cost sum_{t=1}^T gamma^{t-1} r_t over the training
/// horizon T, initial states scaled by exp(U(log initial_scale_min, log initial_scale_max)) as the
/// learner scales them, no exploration) on min(test.episodes, 500) episodes of the scenario's seed,
/// common random numbers (when `figures`; without, nothing is evaluated and the report has no table);
/// writes fig-training.csv (iteration, batch mean, moving average over max(1, iterations / 20)),
/// fig-baselines.csv (policy, mean, 95% normal interval) and, when `figures` and gnuplot is
/// available, fig-learning-curve.png (the batch mean and its moving average per iteration, log
/// axis, with each evaluated policy's mean as a horizontal line in its colour); then report.html
/// (command line, version, scenario and hash, seed, timing, the training summary and the table of
/// the evaluated policies, the figure, the resolved scenario with the learner section). Returns
/// the names of the figures drawn.
std::vector<std::string> WriteTrainReport(const std::string& dir, const TrainJob& job, const TrainResult& result,
                                          const RunInfo& info, bool figures);

/// A preformatted block of a report: its element id, heading and text (shown in a <pre>).
struct ReportBlock {
  std::string id;
  std::string heading;
  std::string text;
};

/// A report page of any command (wcs linearisation-study, sweeps): the title, the run table
/// (command line, wcs version, then `details` in order: seed, timing, ...), the tables as the
/// command prints them, every figure and the input files.
struct ReportPage {
  std::string title;         ///< "wcs linearisation-study: paper-noisy"
  std::string command_line;  ///< as typed
  std::vector<std::pair<std::string, std::string>> details;
  std::vector<ReportBlock> tables;    ///< under their headings, in order
  std::vector<std::string> figures;   ///< PNG files in the folder, embedded as data URIs
  std::vector<ReportBlock> inputs;    ///< the resolved scenario, the sweep file, ... (after the figures)
};

/// Writes `dir`/report.html atomically: one self-contained page (no network, no other file) in
/// the style of WriteRunReport's, with the element ids "run" (the run table), each block's id and
/// each figure's "fig-" stem (fig-NAME for fig-NAME.png and for NAME.png). A figure missing from `dir` is left out.
void WriteReportPage(const std::string& dir, const ReportPage& page);

/// The files WriteRunReport may write (for CheckOutputDirectory).
extern const std::vector<std::string> kReportFiles;

}  // namespace wcs::studies

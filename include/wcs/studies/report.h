#pragma once
// The figures and the report of a simulate or evaluate run (docs/statistics.md): gnuplot figures
// of the cost distributions, the paired ratios and the per-plant breakdown, and report.html, one
// self-contained file (figures embedded as data URIs, no network access) with the command line,
// seed, version, timing, the statistics tables, the figures and the resolved scenario.

#include <string>
#include <utility>
#include <vector>

#include "wcs/rl/evaluate.h"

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

/// One colour per policy (by its position in the run), the same in every figure of a run: the
/// 10 colours of Tableau 10, repeating after 10. "#rrggbb".
std::string PolicyColour(std::size_t k);

/// Writes into `dir` the figure data (fig-costs.csv, fig-paired.csv, fig-plants.csv), and, when
/// `figures` and gnuplot is available, the figures fig-cost-distribution.png (ECDF of the
/// episode costs per policy on a log axis), fig-paired-ratio.png (ratio of means to the reference
/// with its interval) and fig-per-plant.png (mean cost and delivered share per plant); then
/// report.html. Returns the names of the figures drawn.
std::vector<std::string> WriteRunReport(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                                        const RunInfo& info, bool figures, const ReportExtras& extras = {});

/// The files WriteRunReport may write (for CheckOutputDirectory).
extern const std::vector<std::string> kReportFiles;

}  // namespace wcs::studies

#pragma once
// wcs linearisation-study as a whole (docs/linearisation-study.md): the study over the grid of
// amplitudes and noise scales (linearisation_study.h), the learning cross-check (a policy trained
// on each model, all evaluated on the nonlinear plant), the output folder and the terminal report.

#include <functional>
#include <string>
#include <vector>

#include "wcs/policy/policy.h"
#include "wcs/rl/environment.h"
#include "wcs/studies/linearisation_study.h"
#include "wcs/studies/training.h"

namespace wcs::studies {

/// One row of crosscheck.csv: one policy at one amplitude, evaluated on the nonlinear plant.
struct CrossCheckRow {
  double amplitude = 0.0;
  std::string policy;
  rl::CostSummary summary;
  PairedGap to_heuristic;          ///< against the control-aware heuristic, paired episodes
  PairedGap to_trained_nonlinear;  ///< against the policy trained on the nonlinear model
  double left = 0.0;               ///< fraction of episodes that left the region (NaN: no region)
  /// The statistics of rl::ComputeStatistics over the policies at this amplitude, the reference
  /// the control-aware heuristic: this policy's mean with its interval, median, quantiles, and
  /// the paired ratio to control-aware with its interval and win rate.
  rl::CostStatistics statistics;
  rl::PairedStatistics to_heuristic_paired;
};

/// A named policy of the cross-check.
struct NamedPolicy {
  std::string name;
  const policy::AllocationPolicy* policy = nullptr;
};

/// Evaluates every policy at every amplitude of `options` on `system` (EvaluateAtAmplitude), rows
/// amplitude-major in the order of `policies`. The gaps are paired over the episodes where
/// neither policy diverged nor had a non-finite cost; `policies[heuristic]` and
/// `policies[trained_nonlinear]` are the references of to_heuristic and to_trained_nonlinear.
/// `done` (may be empty) is called after each amplitude.
std::vector<CrossCheckRow> CrossCheck(const rl::System& system, const std::vector<NamedPolicy>& policies,
                                      std::size_t heuristic, std::size_t trained_nonlinear, const ValidityRegion& region,
                                      const StudyOptions& options, const std::function<void(double amplitude)>& done);

/// crosscheck.csv: header and one row per CrossCheckRow.
std::string CrossCheckCsv(const std::vector<CrossCheckRow>& rows);

/// The least-squares slope of log(RMS error) on log(amplitude) over the points of noise scale
/// `scale`, as the report line "noise scale S: least-squares slope ... = X.XXX".
std::string OrderLine(const std::vector<StudyPoint>& points, double scale);

/// Everything the study runs with, resolved by the caller.
struct LinearisationStudyConfig {
  const rl::System* system = nullptr;  ///< the scenario in nonlinear mode (its seed is options.seed)
  const policy::AllocationPolicy* policy = nullptr;  ///< the policy of both loops
  std::string policy_label;   ///< its name or policy file
  std::string scenario_file;  ///< as given, for summary.json
  std::vector<std::string> overrides;
  ValidityRegion region;
  StudyOptions options;
  double sigma_ref = 1.0;  ///< InitialScaleReference(*system)
  bool crosscheck = true;
  TrainJob train_linearised, train_nonlinear;  ///< the cross-check's trainings (when crosscheck)
};

struct LinearisationStudyResult {
  std::vector<StudyPoint> points;     ///< amplitudes fastest, then noise scales
  std::vector<CrossCheckRow> rows;    ///< empty without the cross-check
  TrainResult trained_linearised, trained_nonlinear;
  bool figure = false;                ///< fig-linearisation.png drawn
};

/// Runs the study point by point and, when config.crosscheck, RunCrossCheck. `progress` (may be
/// empty) receives one-line messages.
LinearisationStudyResult RunLinearisationStudy(const LinearisationStudyConfig& config,
                                               const std::function<void(const std::string&)>& progress);

/// The cross-check alone, into result->rows and the trainings (training on the linearised, then
/// the nonlinear model; policies trained-linearised, trained-nonlinear, control-aware), for a
/// result whose study points are done. Its first progress line gives the expected duration,
/// extrapolated from `study_seconds` (the study's wall time) by episode-steps.
void RunCrossCheck(const LinearisationStudyConfig& config, double study_seconds, LinearisationStudyResult* result,
                   const std::function<void(const std::string&)>& progress);

/// summary.json: the inputs, the slopes per noise scale, the cross-check's training and the
/// resolved scenario.
std::string LinearisationStudyJson(const LinearisationStudyConfig& config, const LinearisationStudyResult& result);

/// Writes scenario.yaml, study.csv, fig-linearisation.csv, summary.json and, with the cross-check,
/// crosscheck.csv and train-linearised/, train-nonlinear/ into `dir` (created), and draws the
/// figure when gnuplot is there (sets result->figure).
void WriteLinearisationStudy(const std::string& dir, const LinearisationStudyConfig& config, LinearisationStudyResult* result);

/// The terminal report: the setup, one row per point, the orders and the cross-check table.
std::string LinearisationStudyReport(const std::string& dir, const LinearisationStudyConfig& config,
                                     const LinearisationStudyResult& result);

/// report.html in `dir` (WriteReportPage, after WriteLinearisationStudy): the command line, version,
/// scenario and hash, seed, points and episodes, timing (`seconds`: the study's wall time, then the
/// cross-check's when config.crosscheck), the terminal report (LinearisationStudyReport with
/// `shown_dir`) split into the blocks "study" and, with the cross-check, "crosscheck", the figure
/// fig-linearisation.png and the resolved scenario ("scenario").
void WriteLinearisationReport(const std::string& dir, const std::string& shown_dir, const LinearisationStudyConfig& config,
                              const LinearisationStudyResult& result, const std::string& command_line,
                              const std::vector<double>& seconds);

}  // namespace wcs::studies

#pragma once
// A scenario's experiment end to end (wcs reproduce, docs/reproducing-the-paper.md): training, the
// evaluation of the learned policy against every built-in baseline on common random numbers with
// the paired statistics, example trajectories, the figures and report.html. The paper's two
// experiments are the scenarios paper-clean and paper-noisy.

#include <functional>
#include <string>
#include <vector>

#include "wcs/rl/evaluate.h"
#include "wcs/studies/training.h"

namespace wcs::studies {

/// The folders a scenario NAME is looked for in, in order: ./scenarios, the installed data folder
/// next to the running executable (<prefix>/share/wcs/scenarios for <prefix>/bin/wcs), and the
/// source tree's scenarios/ folder wcs was built from.
std::vector<std::string> ScenarioSearchPath();

/// The first FOLDER/NAME.yaml of ScenarioSearchPath() that exists. Throws wcs::InputError naming
/// scenarios/NAME.yaml when there is none.
std::string FindScenario(const std::string& name);

/// What `wcs reproduce ARG` runs: ARG is a scenario file when it names an existing file or ends in
/// .yaml/.yml, else a scenario name looked up with FindScenario (paper-clean, paper-noisy, or any
/// other shipped scenario). `name` is the file's stem (the default --out is runs/NAME).
struct ReproduceTarget {
  std::string path;  ///< the scenario file
  std::string name;  ///< its stem: "paper-noisy" for scenarios/paper-noisy.yaml
};
ReproduceTarget ResolveReproduceTarget(const std::string& arg);

struct ReproduceOptions {
  std::string experiment;  ///< the name in the outputs (the scenario's name)
  std::string scenario_file;  ///< where the scenario came from, for summary.json
  /// The scenario and learner, with learner.train.seed and .threads set. The evaluation uses the
  /// scenario's seed (independent of the training streams).
  TrainJob job;
  int test_episodes = 0;  ///< 0: the scenario's test.episodes
  int threads = 1;        ///< evaluation worker threads; results do not depend on it
  std::string out_dir;    ///< created if missing; files in it are overwritten
  /// The paired statistics (their seed and threads are the evaluation's) and their reference
  /// ("" : control-aware).
  rl::StatisticsOptions statistics;
  std::string reference;
  bool figures = true;       ///< draw the figures (when gnuplot is available)
  std::string command_line;  ///< for report.html
};

struct ReproduceResult {
  TrainResult trained;
  rl::Evaluation evaluation;  ///< learned first, then rl::BuiltinPolicyNames()
  bool figures = false;       ///< gnuplot drew the figures (else only their data and scripts)
  double evaluation_seconds = 0.0;
};

/// The files Reproduce writes that an earlier run leaves (CheckOutputDirectory refuses a folder
/// holding one of them without --force).
extern const std::vector<std::string> kReproduceFiles;

/// Trains (with pre-training when the learner has any), evaluates the learned policy against
/// every built-in baseline on common random numbers with the paired statistics, and writes into
/// options.out_dir: the training outputs (WriteTrainOutputs), eval.csv, summary.json,
/// trajectory-POLICY.csv (test episode 0, formats::TrajectoryCsv), training-curve.csv
/// (iteration, mean_cost, moving average over 1/20 of the run), eval-wide.csv (one column of test
/// costs per policy), slice.csv (the learned power to plant 1 over its first state in
/// x*_0 +- 6 sigma_0 (sigma_0 its initial standard deviation, 1 when zero) and its fading in
/// [0, 3/lambda_1], the other plants at x*, h = 1/lambda; 61 x 61, gnuplot blocks), the figures
/// fig-*.gp/.png, and through WriteRunReport the statistics figures and report.html.
/// `progress` (may be empty) receives one-line messages: the phases, and, unless `iteration` is
/// given, the mean training cost every tenth of the iterations; `iteration` (may be empty) is
/// called after every training iteration.
ReproduceResult Reproduce(const ReproduceOptions& options, const std::function<void(const std::string&)>& progress,
                          const std::function<void(const rl::IterationStats&)>& iteration = {});
/// The terminal report: the training and test lines, the evaluation table, where the results are.
std::string ReproduceReport(const ReproduceOptions& options, const ReproduceResult& result);

}  // namespace wcs::studies

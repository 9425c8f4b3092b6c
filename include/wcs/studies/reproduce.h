#pragma once
// One of the paper's experiments end to end (wcs reproduce, docs/reproduce.md): training, the
// evaluation of the learned policy against every built-in baseline on common random numbers,
// example trajectories, the figure data and the figures.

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

struct ReproduceOptions {
  std::string experiment;  ///< paper-clean or paper-noisy: the name in the outputs
  /// The scenario and learner, with learner.train.seed and .threads set. The evaluation uses the
  /// scenario's seed (independent of the training streams).
  TrainJob job;
  int test_episodes = 0;  ///< 0: the scenario's test.episodes
  int threads = 1;        ///< evaluation worker threads; results do not depend on it
  std::string out_dir;    ///< created if missing; files in it are overwritten
};

struct ReproduceResult {
  TrainResult trained;
  rl::Evaluation evaluation;  ///< learned first, then rl::BuiltinPolicyNames()
  bool figures = false;       ///< gnuplot drew the figures (else only their data and scripts)
};

/// Trains, evaluates and writes into options.out_dir: the training outputs (WriteTrainOutputs),
/// eval.csv, summary.json, trajectory-POLICY.csv (test episode 0: step, time and per plant x0, h,
/// p, success), training-curve.csv (iteration, mean_cost, moving average over 1/20 of the run),
/// eval-wide.csv (one column of test costs per policy), slice.csv (the learned power to plant 1
/// over x0 in x*0 +- 6 and h in [0, 3], the other plants at x*, h = 1/lambda; 61 x 61, gnuplot
/// blocks) and the figures fig-*.gp/.png. `progress` (may be empty) receives one-line messages:
/// the phases and the mean training cost every tenth of the iterations.
ReproduceResult Reproduce(const ReproduceOptions& options, const std::function<void(const std::string&)>& progress);

/// The terminal report: the training and test lines, the evaluation table, where the results are.
std::string ReproduceReport(const ReproduceOptions& options, const ReproduceResult& result);

}  // namespace wcs::studies

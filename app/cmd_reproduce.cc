// wcs reproduce: one of the paper's experiments end to end: pre-training, training, evaluation on
// common random numbers against every baseline, example trajectories and the figures.

#include <cstdio>
#include <iostream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/learner_flags.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/studies/reproduce.h"

namespace wcs::app {

int RunReproduce(const Args& args) {
  po::options_description options("options");
  std::string experiment, out_dir;
  long long seed = -1, test_episodes = -1;
  LearnerFlags learner_flags;
  int threads = 2;
  options.add_options()
      ("experiment", po::value(&experiment)->required(), "paper-clean or paper-noisy")
      ("out", po::value(&out_dir), "output directory [default: runs/EXPERIMENT]")
      ("seed", po::value(&seed), "training seed [default: the scenario's seed]; evaluation uses the scenario's seed")
      ("test-episodes", po::value(&test_episodes), "test episodes [default: the scenario's test.episodes]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("force", "overwrite the results of an earlier run in --out")
      ("quiet", "no progress output");
  learner_flags.Add(options, /*training_shape=*/false);
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("experiment", 1);
  po::variables_map vm;
  if (!ParseCommandLine("reproduce", "paper-clean|paper-noisy [--out DIR] [--seed S] [--threads K] [--set KEY.PATH=VALUE ...]", args, options,
                        positional, vm))
    return 0;
  WCS_REQUIRE(experiment == "paper-clean" || experiment == "paper-noisy",
              "reproduce: expected paper-clean or paper-noisy, got '" << experiment << "'");
  learner_flags.Validate(vm);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(!vm.count("test-episodes") || (test_episodes > 0 && test_episodes <= 10000000), "--test-episodes must be in [1, 1e7]");
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  if (!vm.count("out")) out_dir = "runs/" + experiment;
  formats::CheckOutputDirectory(out_dir, {"train.csv", "policy.json", "eval.csv", "summary.json"}, vm.count("force") > 0);
  const bool quiet = vm.count("quiet") > 0;

  studies::ReproduceOptions ro;
  ro.experiment = experiment;
  ro.out_dir = out_dir;
  ro.threads = threads;
  ro.test_episodes = vm.count("test-episodes") ? static_cast<int>(test_episodes) : 0;
  studies::TrainJob& job = ro.job;
  job.scenario = formats::LoadScenario(studies::FindScenario(experiment), overrides);
  job.learner = learner_flags.Resolve(job.scenario, vm, /*paper_pretrain=*/experiment == "paper-noisy");
  job.learner.train.threads = threads;
  job.learner.train.seed = vm.count("seed") ? static_cast<std::uint64_t>(seed) : job.scenario.spec.seed;

  const studies::ReproduceResult result = studies::Reproduce(ro, [quiet](const std::string& line) {
    if (!quiet) std::fprintf(stderr, "%s\n", line.c_str());
  });
  if (!result.figures)
    std::fprintf(stderr, "reproduce: gnuplot (pngcairo) not found, figures skipped; their data and scripts are in %s\n", out_dir.c_str());
  std::cout << studies::ReproduceReport(ro, result);
  return 0;
}

}  // namespace wcs::app

// wcs reproduce: a scenario's experiment end to end (the paper's two, paper-clean and paper-noisy,
// or any scenario file): pre-training, training, evaluation on common random numbers against every
// baseline with the paired statistics, example trajectories, the figures and report.html.

#include <cstdio>
#include <iostream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/learner_flags.h"
#include "app/progress.h"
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
      ("experiment", po::value(&experiment)->required(),
       "a scenario file (YAML), or the name of a shipped scenario: paper-clean, paper-noisy, ...")
      ("out", po::value(&out_dir), "output directory [default: runs/NAME, NAME the scenario file's stem]")
      ("seed", po::value(&seed), "training seed [default: the scenario's seed]; evaluation uses the scenario's seed")
      ("test-episodes", po::value(&test_episodes), "test episodes [default: the scenario's test.episodes]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("force", "overwrite the results of an earlier run in --out")
      ("no-figures", "no gnuplot figures (their data and report.html are written)")
      ("quiet", "no progress output");
  learner_flags.Add(options, /*training_shape=*/false);
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  StatisticsFlags stats_flags;
  AddStatisticsOptions(options, &stats_flags);
  po::positional_options_description positional;
  positional.add("experiment", 1);
  po::variables_map vm;
  if (!ParseCommandLine("reproduce", "SCENARIO|paper-clean|paper-noisy [--out DIR] [--seed S] [--threads K] [--set KEY.PATH=VALUE ...]", args, options,
                        positional, vm))
    return 0;
  learner_flags.Validate(vm);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(!vm.count("test-episodes") || (test_episodes > 0 && test_episodes <= 10000000), "--test-episodes must be in [1, 1e7]");
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  const rl::StatisticsOptions stats = StatisticsFromFlags(stats_flags);
  if (!stats_flags.reference.empty()) {  // checked before any work
    std::vector<std::string> names = {"learned"};
    for (const std::string& n : rl::BuiltinPolicyNames()) names.push_back(n);
    rl::ReferenceIndex(names, stats_flags.reference);
  }
  const studies::ReproduceTarget target = studies::ResolveReproduceTarget(experiment);
  if (!vm.count("out")) out_dir = "runs/" + target.name;
  formats::CheckOutputDirectory(out_dir, studies::kReproduceFiles, vm.count("force") > 0);
  const bool quiet = vm.count("quiet") > 0;

  studies::ReproduceOptions ro;
  ro.threads = threads;
  ro.test_episodes = vm.count("test-episodes") ? static_cast<int>(test_episodes) : 0;
  ro.statistics = stats;
  ro.reference = stats_flags.reference;
  ro.figures = vm.count("no-figures") == 0;
  ro.command_line = CommandLine("reproduce", args);
  ro.scenario_file = target.path;
  studies::TrainJob& job = ro.job;
  job.scenario = formats::LoadScenario(target.path, overrides);
  ro.experiment = job.scenario.spec.name;
  // --preset paper: the paper pre-trains on the heuristic in its noisy experiment only.
  job.learner = learner_flags.Resolve(job.scenario, vm, /*paper_pretrain=*/ro.experiment != "paper-clean");
  job.learner.train.threads = threads;
  job.learner.train.seed = vm.count("seed") ? static_cast<std::uint64_t>(seed) : job.scenario.spec.seed;
  studies::CheckTrainJob(job);  // sizes and memory, before anything is written

  // Locked for the run; written into a staging folder beside --out, put in place at the end.
  formats::OutputDirectory out(out_dir, /*staged=*/true);
  ro.out_dir = out.path();
  const std::string label = "reproduce " + ro.experiment + ": training";
  ProgressLine bar(label, job.learner.train.iterations, ShowProgress(quiet));
  bool started = false;  // the clock starts at the first iteration, after any pre-training
  const studies::ReproduceResult result = studies::Reproduce(
      ro,
      [&bar](const std::string& line) {
        if (line.rfind("reproduce ", 0) == 0 && line.find(": training (") != std::string::npos) return;  // the bar says it
        bar.Finish();
        bar.Message(line);
      },
      [&](const rl::IterationStats& s) {
        if (!started) bar.Restart(label, job.learner.train.iterations);
        started = true;
        char extra[64];
        std::snprintf(extra, sizeof extra, "cost %.4g", s.mean_cost);
        bar.Update(s.iteration + 1, extra);
      });
  bar.Finish();
  out.Commit();
  ro.out_dir = out_dir;
  if (ro.figures && !result.figures)
    std::fprintf(stderr, "reproduce: gnuplot (pngcairo) not found, figures skipped; their data and scripts are in %s\n", out_dir.c_str());
  std::cout << studies::ReproduceReport(ro, result);
  return 0;
}

}  // namespace wcs::app

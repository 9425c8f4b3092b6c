// wcs simulate: a scenario's closed loops under fixed allocation policies, on common random
// numbers, with the test cost of docs/model.md: sum_{t=1}^T r_t, r_t the stage cost of the state
// after the allocation of step t-1.

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/progress.h"
#include "wcs/common/check.h"
#include "wcs/formats/dp_table.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/output.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"
#include "wcs/rl/presets.h"
#include "wcs/studies/report.h"
#include "wcs/studies/simulation.h"

namespace wcs::app {

int RunSimulate(const Args& args) {
  po::options_description options("options");
  std::string scenario_path, policies_arg = "control-aware", out_dir;
  long long episodes = -1, horizon = -1, seed = -1;
  int threads = 1;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML)")
      ("policy", po::value(&policies_arg)->default_value(policies_arg),
       ("allocation policy, or a comma-separated list evaluated on common random numbers: " + PolicyNamesHelp()).c_str())
      ("episodes", po::value(&episodes), "number of episodes [default: the scenario's test.episodes]")
      ("horizon", po::value(&horizon), "steps per episode T [default: the scenario's test.horizon]")
      ("seed", po::value(&seed), "random seed [default: the scenario's seed]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("out", po::value(&out_dir), "write costs.csv, trajectory-POLICY.csv, summary.json, scenario.yaml, figures and report.html here")
      ("json", "print the statistics as one JSON object with a \"policies\" list")
      ("force", "overwrite the results of an earlier run in --out")
      ("quiet", "no progress display (shown on a terminal for runs longer than a second)")
      ("no-figures", "with --out: write report.html without figures (no gnuplot run)");
  std::string trajectories_arg = "0";
  options.add_options()
      ("trajectories", po::value(&trajectories_arg)->default_value(trajectories_arg),
       "with --out: the test episodes whose trajectories (every policy, every plant) and trajectory figure are written: "
       "comma-separated episode indices, best and worst (the reference policy's least and largest test cost)");
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  StatisticsFlags stats_flags;
  AddStatisticsOptions(options, &stats_flags);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("simulate", "SCENARIO [--policy P] [--episodes N] [--horizon T] [--seed S] [--threads K] [--out DIR [--trajectories LIST]] [--json] [--set KEY.PATH=VALUE ...]",
                        args, options, positional, vm))
    return 0;

  // Everything that can be wrong with the input is checked before any work or output.
  WCS_REQUIRE(!vm.count("episodes") || (episodes > 0 && episodes <= 100000000),
              "--episodes must be in [1, 1e8], got " << episodes);
  WCS_REQUIRE(!vm.count("horizon") || (horizon > 0 && horizon <= 10000000), "--horizon must be in [1, 1e7], got " << horizon);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  const std::vector<std::string> names = rl::ParsePolicyList("--policy", policies_arg);
  const rl::StatisticsOptions stats = StatisticsFromFlags(stats_flags);
  if (!stats_flags.reference.empty()) rl::ReferenceIndex(names, stats_flags.reference);  // checked before any work
  formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  // The learner: section is not used here, but a bad one is an error like anywhere else.
  formats::ParseLearner(scenario, rl::TunedLearner(), /*apply=*/false);
  if (vm.count("seed")) scenario.spec.seed = static_cast<std::uint64_t>(seed);
  const rl::System system = formats::BuildSystem(scenario);
  if (vm.count("out")) formats::CheckOutputDirectory(out_dir, studies::kSimulationFiles, vm.count("force") > 0);

  rl::SimulationOptions so;
  so.episodes = vm.count("episodes") ? static_cast<int>(episodes) : system.spec().test_episodes;
  so.horizon = vm.count("horizon") ? static_cast<int>(horizon) : system.spec().test_horizon;
  so.seed = system.spec().seed;
  so.threads = threads;
  // The chosen episodes are rerun afterwards with their trajectories recorded (RecordTrajectories).
  so.record_trajectory = false;
  WCS_REQUIRE(vm["trajectories"].defaulted() || vm.count("out"),
              "--trajectories: expected --out DIR to write the trajectories into, got '" << trajectories_arg << "' without --out");
  const std::vector<studies::TrajectoryChoice> trajectory_choices =
      studies::ParseTrajectoryList("--trajectories", trajectories_arg, so.episodes);
  formats::CheckDpHorizons(names, so.horizon);  // a dp:FILE table is made for one horizon
  // Locked for the run; written into a staging folder beside --out, put in place at the end.
  std::optional<formats::OutputDirectory> out;
  if (vm.count("out")) out.emplace(out_dir, /*staged=*/true);
  ProgressLine bar("simulate", so.episodes, ShowProgress(vm.count("quiet") > 0));
  bar.SetDelay(1.0);
  so.progress = [&bar](int done) { bar.Update(done); };
  const auto t0 = std::chrono::steady_clock::now();
  const rl::Evaluation ev =
      rl::EvaluateNamedPolicies(system, nullptr, names, so, rl::PolicyRegistry::Global(), stats_flags.reference, stats);
  bar.Finish();
  if (out) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::vector<studies::EpisodeTrajectories> trajectories = studies::RecordTrajectories(
        system, nullptr, names, ev, studies::ResolveTrajectories(trajectory_choices, ev));
    studies::WriteSimulationOutputs(out->path(), system, ev);
    studies::WriteTrajectories(out->path(), system, ev, trajectories);
    studies::RunInfo info{"simulate", CommandLine("simulate", args), seconds};
    studies::WriteRunReport(out->path(), system, ev, info, vm.count("no-figures") == 0, trajectories);
    out->Commit();
  }

  if (vm.count("json")) {
    std::cout << formats::SimulationJson(ev) << "\n";
  } else {
    std::cout << formats::SimulationTable(system, ev);
    if (vm.count("per-plant")) std::cout << "per plant:\n" << formats::PlantBreakdownTable(ev);
    if (vm.count("out")) std::printf("results written to %s\n", out_dir.c_str());
  }
  return 0;
}

}  // namespace wcs::app

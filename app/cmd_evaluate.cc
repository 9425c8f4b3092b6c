// wcs evaluate: policies compared on common random numbers, with the win rate of the first
// (a trained policy from --policy-file, else the first of --policy) against every other.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/progress.h"
#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/output.h"
#include "wcs/formats/dp_table.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"
#include "wcs/rl/presets.h"
#include "wcs/studies/report.h"
#include "wcs/studies/simulation.h"

namespace wcs::app {

int RunEvaluate(const Args& args) {
  po::options_description options("options");
  std::string scenario_path, policy_file, out_dir, policies_arg, action_arg = "mean";
  long long episodes = -1, horizon = -1, seed = -1;
  int threads = 1;
  double action_std = 0.0;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML)")
      ("policy-file", po::value(&policy_file), "policy.json written by wcs train: the policy compared with the others")
      ("policy", po::value(&policies_arg),
       ("comma-separated policies to evaluate beside it [default: equal,control-aware,myopic-optimal]; registered: " +
        PolicyNamesHelp()).c_str())
      ("episodes", po::value(&episodes), "test episodes [default: the scenario's test.episodes]")
      ("horizon", po::value(&horizon), "test horizon [default: the scenario's test.horizon]")
      ("seed", po::value(&seed), "evaluation seed [default: the scenario's seed]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("out", po::value(&out_dir), "write eval.csv, trajectory-POLICY.csv, summary.json, scenario.yaml, figures and report.html here")
      ("action", po::value(&action_arg)->default_value(action_arg),
       "the trained policy's actions: mean (its mean action) or sample (draws of its head from the policy streams of "
       "the evaluation seed; gaussian-softmax and water-fill with the file's exploration_std)")
      ("action-std", po::value(&action_std),
       "with --action sample: the std of a gaussian-softmax or water-fill policy's sampled logits [default: the policy file's exploration_std]")
      ("allow-other-scenario", "evaluate a policy trained on another scenario of the same shape")
      ("force", "overwrite the results of an earlier run in --out")
      ("quiet", "no progress display (shown on a terminal for runs longer than a second)")
      ("no-figures", "with --out: write report.html without figures (no gnuplot run)")
      ("json", "print the summary as JSON");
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
  if (!ParseCommandLine("evaluate", "SCENARIO [--policy-file FILE] [--policy P1,P2,...] [--episodes N] [--seed S] [--out DIR [--trajectories LIST]] [--json] [--set KEY.PATH=VALUE ...]", args,
                        options, positional, vm))
    return 0;
  WCS_REQUIRE(!vm.count("episodes") || (episodes > 0 && episodes <= 100000000), "--episodes must be in [1, 1e8], got " << episodes);
  WCS_REQUIRE(!vm.count("horizon") || (horizon > 0 && horizon <= 10000000), "--horizon must be in [1, 1e7], got " << horizon);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  const bool trained = vm.count("policy-file") > 0;
  policy::ActionMode action = policy::ActionMode::kMean;
  WCS_REQUIRE(policy::ParseActionMode(action_arg, &action), "--action: expected mean or sample, got '" << action_arg << "'");
  WCS_REQUIRE(trained || vm["action"].defaulted(),
              "--action: expected a --policy-file (only a trained policy has sampled actions), got '" << action_arg
                                                                                                 << "' without one");
  WCS_REQUIRE(!vm.count("action-std") || (action == policy::ActionMode::kSample && std::isfinite(action_std) && action_std > 0),
              "--action-std: expected a number > 0 with --action sample, got " << formats::FormatDouble(action_std)
                                                                               << (action == policy::ActionMode::kSample ? "" : " without it"));
  // Without --policy: the baselines that fit the scenario (rl::DefaultPolicyNames), once it is built.
  std::vector<std::string> names =
      vm.count("policy") ? rl::ParsePolicyList("--policy", policies_arg) : std::vector<std::string>{};
  WCS_REQUIRE(trained || names.size() >= 2 || vm.count("policy") == 0,
              "--policy: expected at least two policies to compare (or a --policy-file), got '" << policies_arg << "'");
  const rl::StatisticsOptions stats = StatisticsFromFlags(stats_flags);
  if (vm.count("out")) formats::CheckOutputDirectory(out_dir, studies::kEvaluationFiles, vm.count("force") > 0);

  formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  // The learner: section is not used here, but a bad one is an error like anywhere else.
  formats::ParseLearner(scenario, rl::TunedLearner(), /*apply=*/false);
  if (vm.count("seed")) scenario.spec.seed = static_cast<std::uint64_t>(seed);
  const rl::System system = formats::BuildSystem(scenario);
  if (!vm.count("policy")) names = rl::DefaultPolicyNames(system);
  formats::PolicyFileInfo policy_info;
  std::unique_ptr<policy::LearnedPolicy> learned;
  if (trained) {
    learned = formats::LoadPolicy(policy_file, system, vm.count("allow-other-scenario") > 0, &policy_info);
    // Sampled Gaussian-softmax actions take the exploration std the file records (or --action-std).
    const double sigma = vm.count("action-std") ? action_std : policy_info.exploration_std;
    WCS_REQUIRE(action == policy::ActionMode::kMean || learned->dirichlet() || sigma > 0,
                policy_file << ": exploration_std: expected a number > 0 for --action sample (files written before 0.2.0 "
                               "do not record it; pass --action-std), got none");
    learned->set_action(action, sigma);
  }
  rl::SimulationOptions so;
  so.episodes = vm.count("episodes") ? static_cast<int>(episodes) : system.spec().test_episodes;
  so.horizon = vm.count("horizon") ? static_cast<int>(horizon) : system.spec().test_horizon;
  so.seed = system.spec().seed;
  so.threads = threads;
  WCS_REQUIRE(vm["trajectories"].defaulted() || vm.count("out"),
              "--trajectories: expected --out DIR to write the trajectories into, got '" << trajectories_arg << "' without --out");
  const std::vector<studies::TrajectoryChoice> trajectory_choices =
      studies::ParseTrajectoryList("--trajectories", trajectories_arg, so.episodes);
  formats::CheckDpHorizons(names, so.horizon);  // a dp:FILE table is made for one horizon
  if (!stats_flags.reference.empty()) {  // checked before any work
    std::vector<std::string> all = names;
    if (learned) all.insert(all.begin(), learned->name());
    rl::ReferenceIndex(all, stats_flags.reference);
  }
  // Locked for the run; written into a staging folder beside --out, put in place at the end.
  std::optional<formats::OutputDirectory> out;
  if (vm.count("out")) out.emplace(out_dir, /*staged=*/true);
  ProgressLine bar("evaluate", so.episodes, ShowProgress(vm.count("quiet") > 0));
  bar.SetDelay(1.0);
  so.progress = [&bar](int done) { bar.Update(done); };
  const auto t0 = std::chrono::steady_clock::now();
  rl::Evaluation ev;
  try {
    ev = rl::EvaluateNamedPolicies(system, learned.get(), names, so, rl::PolicyRegistry::Global(), stats_flags.reference,
                                   stats);
  } catch (const NumericalError& e) {
    // Only the learned policy has a head (softmax, Dirichlet or water-fill): name its file and the likely cause.
    if (!learned || (std::string(e.what()).rfind("softmax:", 0) != 0 && std::string(e.what()).rfind("dirichlet:", 0) != 0 &&
                     std::string(e.what()).rfind("water-fill:", 0) != 0))
      throw;
    throw NumericalError(policy_file + ": params: the policy's outputs are not finite (" + e.what() +
                         "): its weights overflow the network (largest |parameter| " +
                         formats::FormatDouble(learned->params().cwiseAbs().maxCoeff()) + ")");
  }
  bar.Finish();
  if (out) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::vector<studies::EpisodeTrajectories> trajectories = studies::RecordTrajectories(
        system, learned.get(), names, ev, studies::ResolveTrajectories(trajectory_choices, ev));
    studies::WriteEvaluationOutputs(out->path(), system, ev, trained ? policy_file : "", policy_info, learned.get());
    studies::WriteTrajectories(out->path(), system, ev, trajectories);
    studies::RunInfo info{"evaluate", CommandLine("evaluate", args), seconds};
    studies::WriteRunReport(out->path(), system, ev, info, vm.count("no-figures") == 0, trajectories);
    out->Commit();
  }
  // A policy trained under an average-power constraint: the constraint's satisfaction, the mean
  // power per step over the test episodes (finite ones) with its 95% interval, for every policy.
  const double p_avg = learned ? policy_info.average_power : 0.0;
  // The trained policy's head and action mode (and the sigma of sampled Gaussian-softmax actions).
  auto action_json = [&]() {
    nlohmann::ordered_json a = {{"mode", policy::ToString(learned->action_mode())}};
    if (learned->action_std() > 0) a["std"] = learned->action_std();
    return a;
  };
  if (vm.count("json") && learned) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(formats::EvaluationJson(ev, "control-aware"));
    j["policy_head"] = policy::ToString(learned->config().head);
    j["action"] = action_json();
    if (p_avg > 0) {
      nlohmann::ordered_json power = nlohmann::ordered_json::array();
      for (const rl::PolicyEvaluation& pe : ev.policies) {
        const rl::CostSummary s = rl::Summarise(pe.result.power, pe.result.diverged);
        power.push_back({{"policy", pe.name}, {"mean", s.mean}, {"std_error", s.std_error},
                         {"ci95", {s.mean - 1.96 * s.std_error, s.mean + 1.96 * s.std_error}}});
      }
      j["average_power"] = {{"constraint", p_avg}, {"policies", power}};
    }
    std::cout << j.dump(1) << "\n";
  } else if (vm.count("json")) {
    std::cout << formats::EvaluationJson(ev, "control-aware") << "\n";
  } else {
    std::printf("scenario %s: %d test episodes x %d steps, seed %llu, common random numbers\n", system.spec().name.c_str(),
                so.episodes, so.horizon, static_cast<unsigned long long>(so.seed));
    if (learned) {
      std::printf("learned policy (%s): %s head, %s actions", policy_file.c_str(), policy::ToString(learned->config().head),
                  policy::ToString(learned->action_mode()));
      if (learned->action_std() > 0) std::printf(" (logit std %s)", formats::FormatDouble(learned->action_std()).c_str());
      std::printf("\n");
    }
    std::cout << formats::EvaluationTable(ev, "control-aware");
    if (vm.count("per-plant")) std::cout << "per plant:\n" << formats::PlantBreakdownTable(ev);
    if (p_avg > 0) {
      std::printf("average power per step (constraint %s, from %s), mean and 95%% interval over the test episodes:\n",
                  formats::FormatDouble(p_avg).c_str(), policy_file.c_str());
      for (const rl::PolicyEvaluation& pe : ev.policies) {
        const rl::CostSummary s = rl::Summarise(pe.result.power, pe.result.diverged);
        std::printf("  %-16s %.4f [%.4f, %.4f]\n", pe.name.c_str(), s.mean, s.mean - 1.96 * s.std_error,
                    s.mean + 1.96 * s.std_error);
      }
    }
  }
  return 0;
}

}  // namespace wcs::app

// wcs evaluate: a learned policy against the baselines on common random numbers.

#include <cstdio>
#include <iostream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/baseline_policies.h"
#include "wcs/rl/evaluate.h"
#include "wcs/version.h"

namespace wcs::app {

int RunEvaluate(const Args& args) {
  po::options_description options("options");
  std::string scenario_path, policy_file, out_dir;
  long long episodes = -1, horizon = -1, seed = -1;
  int threads = 1;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML)")
      ("policy-file", po::value(&policy_file)->required(), "policy.json written by wcs train")
      ("episodes", po::value(&episodes), "test episodes [default: the scenario's test.episodes]")
      ("horizon", po::value(&horizon), "test horizon [default: the scenario's test.horizon]")
      ("seed", po::value(&seed), "evaluation seed [default: the scenario's seed]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("out", po::value(&out_dir), "write eval.csv, summary.json and scenario.yaml here")
      ("allow-other-scenario", "evaluate a policy trained on another scenario of the same shape")
      ("force", "overwrite the results of an earlier run in --out")
      ("json", "print the summary as JSON");
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("evaluate", "SCENARIO --policy-file FILE [--episodes N] [--seed S] [--out DIR] [--json] [--set KEY.PATH=VALUE ...]", args,
                        options, positional, vm))
    return 0;
  WCS_REQUIRE(!vm.count("episodes") || (episodes > 0 && episodes <= 100000000), "--episodes must be in [1, 1e8], got " << episodes);
  WCS_REQUIRE(!vm.count("horizon") || (horizon > 0 && horizon <= 10000000), "--horizon must be in [1, 1e7], got " << horizon);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  if (vm.count("out")) formats::CheckOutputDirectory(out_dir, {"eval.csv", "summary.json", "scenario.yaml"}, vm.count("force") > 0);

  formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  if (vm.count("seed")) scenario.spec.seed = static_cast<std::uint64_t>(seed);
  const rl::System system = formats::BuildSystem(scenario);
  formats::PolicyFileInfo policy_info;
  const auto learned = formats::LoadPolicy(policy_file, system, vm.count("allow-other-scenario") > 0, &policy_info);
  std::vector<std::unique_ptr<policy::AllocationPolicy>> baselines;
  std::vector<const policy::AllocationPolicy*> all = {learned.get()};
  for (const auto& name : rl::BaselinePolicyNames()) {
    baselines.push_back(rl::MakeBaselinePolicy(name, system));
    all.push_back(baselines.back().get());
  }
  rl::SimulationOptions so;
  so.episodes = vm.count("episodes") ? static_cast<int>(episodes) : system.spec().test_episodes;
  so.horizon = vm.count("horizon") ? static_cast<int>(horizon) : system.spec().test_horizon;
  so.seed = system.spec().seed;
  so.threads = threads;
  const rl::Evaluation ev = rl::EvaluatePolicies(system, all, so);
  const std::string json = formats::EvaluationJson(ev, "control-aware");
  if (vm.count("out")) {
    formats::EnsureDirectory(out_dir);
    formats::WriteFileAtomic(out_dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
    formats::WriteFileAtomic(out_dir + "/eval.csv", formats::EvaluationCsv(ev));
    formats::WriteFileAtomic(out_dir + "/summary.json", "{\"wcs_version\": \"" WCS_VERSION "\", \"command\": \"evaluate\", \"scenario\": " +
                                                   formats::JsonString(system.spec().name) + ", \"scenario_hash\": " + formats::JsonString(formats::ScenarioHash(system.spec())) +
                                                   ", \"seed\": " + std::to_string(so.seed) + ", \"policy_file\": " + formats::JsonString(policy_file) +
                                                   ", \"policy_scenario_hash\": " + formats::JsonString(policy_info.scenario_hash) +
                                                   ", \"policy_training_seed\": " + std::to_string(policy_info.seed) +
                                                   ", \"evaluation\": " + json + "}\n");
  }
  if (vm.count("json")) {
    std::cout << json << "\n";
  } else {
    std::printf("scenario %s: %d test episodes x %d steps, seed %llu, common random numbers\n", system.spec().name.c_str(),
                so.episodes, so.horizon, static_cast<unsigned long long>(so.seed));
    std::cout << formats::EvaluationTable(ev, "control-aware");
  }
  return 0;
}

}  // namespace wcs::app

// wcs simulate: a scenario's closed loops under fixed allocation policies, on common random
// numbers, with the test cost of DESIGN.md: sum_{t=1}^T r_t, r_t the stage cost of the state
// after the allocation of step t-1.

#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/policy/policy.h"
#include "wcs/rl/baseline_policies.h"
#include "wcs/rl/simulate.h"
#include "wcs/version.h"

namespace wcs::app {

namespace {

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string SummaryJson(const std::string& policy, const rl::SimulationOptions& o, const rl::CostSummary& s) {
  std::ostringstream os;
  os << "{\"policy\": " << formats::JsonString(policy) << ", \"episodes\": " << o.episodes
     << ", \"horizon\": " << o.horizon << ", \"seed\": " << o.seed << ", \"mean\": " << formats::JsonNumber(s.mean)
     << ", \"std_error\": " << formats::JsonNumber(s.std_error) << ", \"median\": " << formats::JsonNumber(s.median)
     << ", \"std_dev\": " << formats::JsonNumber(s.std_dev) << ", \"diverged\": " << s.diverged << "}";
  return os.str();
}

// Wide CSV of one episode: one row per step k = 0..T; for every plant its state (and observed
// state) components, fading, observed fading, power, packet outcome and applied input. The row of
// k = T holds the final state only.
std::string TrajectoryCsv(const rl::System& system, const rl::Trajectory& tr) {
  std::ostringstream os;
  os << "step,time";
  for (const rl::PlantModel& pm : system.plants()) {
    for (int j = 0; j < pm.n; ++j) os << "," << pm.name << ".x" << j;
    for (int j = 0; j < pm.n; ++j) os << "," << pm.name << ".x_obs" << j;
    os << "," << pm.name << ".h," << pm.name << ".h_obs," << pm.name << ".p," << pm.name << ".success";
    for (int j = 0; j < pm.q; ++j) os << "," << pm.name << ".u" << j;
  }
  os << ",stage_cost\n";
  const int T = static_cast<int>(tr.p.cols());
  for (int k = 0; k <= T; ++k) {
    os << k << "," << formats::FormatDouble(k * system.spec().sample_period);
    const bool full = k < T;
    for (int i = 0; i < system.m(); ++i) {
      const rl::PlantModel& pm = system.plants()[i];
      for (int j = 0; j < pm.n; ++j) os << "," << formats::FormatDouble(tr.x(pm.offset + j, k));
      for (int j = 0; j < pm.n; ++j) os << "," << (full ? formats::FormatDouble(tr.x_obs(pm.offset + j, k)) : "");
      if (full) {
        os << "," << formats::FormatDouble(tr.h(i, k)) << "," << formats::FormatDouble(tr.h_obs(i, k)) << ","
           << formats::FormatDouble(tr.p(i, k)) << "," << static_cast<int>(tr.success(i, k));
      } else {
        os << ",,,,";
      }
      for (int j = 0; j < pm.q; ++j) os << "," << (full ? formats::FormatDouble(tr.u(pm.input_offset + j, k)) : "");
    }
    // stage_cost on row k is r_k (cost of the state x_k reached after step k-1); empty at k = 0.
    os << "," << (k > 0 ? formats::FormatDouble(tr.stage_cost[k - 1]) : "") << "\n";
  }
  return os.str();
}

}  // namespace

int RunSimulate(const Args& args) {
  po::options_description options("options");
  std::string scenario_path, policies_arg = "control-aware", out_dir;
  long long episodes = -1, horizon = -1, seed = -1;
  int threads = 1;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML)")
      ("policy", po::value(&policies_arg)->default_value(policies_arg),
       "allocation policy, or a comma-separated list evaluated on common random numbers: equal, control-aware, myopic-optimal")
      ("episodes", po::value(&episodes), "number of episodes [default: the scenario's test.episodes]")
      ("horizon", po::value(&horizon), "steps per episode T [default: the scenario's test.horizon]")
      ("seed", po::value(&seed), "random seed [default: the scenario's seed]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("out", po::value(&out_dir), "write costs.csv, trajectory-POLICY.csv, summary.json and scenario.yaml here")
      ("json", "print JSON (one object, or an array for several policies)")
      ("force", "overwrite the results of an earlier run in --out");
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("simulate", "SCENARIO [--policy P] [--episodes N] [--horizon T] [--seed S] [--threads K] [--out DIR] [--json] [--set KEY.PATH=VALUE ...]",
                        args, options, positional, vm))
    return 0;

  // Everything that can be wrong with the input is checked before any work or output.
  WCS_REQUIRE(!vm.count("episodes") || (episodes > 0 && episodes <= 100000000),
              "--episodes must be in [1, 1e8], got " << episodes);
  WCS_REQUIRE(!vm.count("horizon") || (horizon > 0 && horizon <= 10000000), "--horizon must be in [1, 1e7], got " << horizon);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  const std::vector<std::string> names = SplitList(policies_arg);
  formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  if (vm.count("seed")) scenario.spec.seed = static_cast<std::uint64_t>(seed);
  const rl::System system = formats::BuildSystem(scenario);
  std::vector<std::unique_ptr<policy::AllocationPolicy>> policies;
  for (const std::string& name : names) policies.push_back(rl::MakeBaselinePolicy(name, system));
  if (vm.count("out")) formats::CheckOutputDirectory(out_dir, {"costs.csv", "summary.json", "scenario.yaml"}, vm.count("force") > 0);

  rl::SimulationOptions so;
  so.episodes = vm.count("episodes") ? static_cast<int>(episodes) : system.spec().test_episodes;
  so.horizon = vm.count("horizon") ? static_cast<int>(horizon) : system.spec().test_horizon;
  so.seed = system.spec().seed;
  so.threads = threads;
  so.record_trajectory = vm.count("out") > 0;

  std::vector<const policy::AllocationPolicy*> views;
  for (const auto& p : policies) views.push_back(p.get());
  const std::vector<rl::SimulationResult> results = rl::SimulateAll(system, views, so);
  std::vector<rl::CostSummary> summaries;
  for (const auto& r : results) summaries.push_back(rl::Summarise(r.cost, r.diverged));

  std::ostringstream json;
  if (names.size() > 1) json << "[";
  for (std::size_t k = 0; k < names.size(); ++k) json << (k ? ", " : "") << SummaryJson(names[k], so, summaries[k]);
  if (names.size() > 1) json << "]";
  json << "\n";

  if (vm.count("out")) {
    formats::EnsureDirectory(out_dir);
    std::ostringstream costs;
    costs << "episode";
    for (const auto& n : names) costs << "," << n << ".cost," << n << ".discounted_cost," << n << ".diverged";
    costs << "\n";
    for (int e = 0; e < so.episodes; ++e) {
      costs << so.first_episode + e;
      for (const auto& r : results)
        costs << "," << formats::FormatDouble(r.cost[e]) << "," << formats::FormatDouble(r.discounted_cost[e]) << ","
              << static_cast<int>(r.diverged[e]);
      costs << "\n";
    }
    std::ostringstream summary;
    summary << "{\"wcs_version\": " << formats::JsonString(WCS_VERSION) << ", \"command\": \"simulate\", \"scenario\": "
            << formats::JsonString(system.spec().name) << ", \"scenario_hash\": " << formats::JsonString(formats::ScenarioHash(system.spec()))
            << ", \"seed\": " << so.seed << ", \"episodes\": " << so.episodes
            << ", \"horizon\": " << so.horizon << ", \"results\": " << (names.size() > 1 ? "" : "[")
            << json.str().substr(0, json.str().size() - 1) << (names.size() > 1 ? "" : "]") << "}\n";
    formats::WriteFileAtomic(out_dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
    formats::WriteFileAtomic(out_dir + "/costs.csv", costs.str());
    for (std::size_t k = 0; k < names.size(); ++k)
      formats::WriteFileAtomic(out_dir + "/trajectory-" + names[k] + ".csv", TrajectoryCsv(system, *results[k].trajectory));
    formats::WriteFileAtomic(out_dir + "/summary.json", summary.str());
  }

  if (vm.count("json")) {
    std::cout << json.str();
  } else {
    std::printf("scenario %s: %d plants, %s dynamics, p_max = %g; %d episodes x %d steps, seed %llu\n",
                system.spec().name.c_str(), system.m(), rl::ToString(system.spec().dynamics), system.spec().p_max,
                so.episodes, so.horizon, static_cast<unsigned long long>(so.seed));
    std::printf("%-16s %14s %12s %14s %9s\n", "policy", "mean cost", "std error", "median", "diverged");
    for (std::size_t k = 0; k < names.size(); ++k) {
      const auto& s = summaries[k];
      std::printf("%-16s %14.2f %12.2f %14.2f %9d\n", names[k].c_str(), s.mean, s.std_error, s.median, s.diverged);
    }
    if (vm.count("out")) std::printf("results written to %s\n", out_dir.c_str());
  }
  return 0;
}

}  // namespace wcs::app

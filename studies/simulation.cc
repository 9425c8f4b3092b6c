#include "wcs/studies/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "formats/json.h"
#include "wcs/common/check.h"
#include "wcs/common/simd.h"
#include "wcs/formats/output.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/version.h"

namespace wcs::studies {

const std::vector<std::string> kSimulationFiles = {"costs.csv", "summary.json", "scenario.yaml"};
const std::vector<std::string> kEvaluationFiles = {"eval.csv", "summary.json", "scenario.yaml"};

std::vector<TrajectoryChoice> ParseTrajectoryList(const std::string& flag, const std::string& text, int episodes) {
  std::vector<TrajectoryChoice> out;
  std::vector<std::string> seen;
  std::string cur;
  auto add = [&] {
    const std::string expected = "expected an episode index 0.." + std::to_string(episodes - 1) + ", best or worst";
    WCS_REQUIRE(!cur.empty(), flag << ": " << expected << ", got an empty entry in '" << text << "'");
    TrajectoryChoice c;
    if (cur == "best") {
      c.kind = TrajectoryChoice::kBest;
    } else if (cur == "worst") {
      c.kind = TrajectoryChoice::kWorst;
    } else {
      bool digits = cur.size() <= 10;
      for (char ch : cur) digits = digits && ch >= '0' && ch <= '9';
      const long long v = digits ? std::stoll(cur) : -1;
      WCS_REQUIRE(digits && v < episodes, flag << ": " << expected << ", got '" << cur << "' in '" << text << "'");
      c.episode = static_cast<int>(v);
      cur = std::to_string(v);  // "007" and "7" are the same episode
    }
    WCS_REQUIRE(std::find(seen.begin(), seen.end(), cur) == seen.end(), flag << ": '" << cur << "' is listed twice in '" << text << "'");
    seen.push_back(cur);
    out.push_back(c);
    cur.clear();
  };
  for (char ch : text) {
    if (ch == ',') add();
    else if (ch != ' ') cur += ch;
  }
  add();
  return out;
}

std::vector<ChosenEpisode> ResolveTrajectories(const std::vector<TrajectoryChoice>& choices, const rl::Evaluation& ev) {
  const rl::SimulationResult& ref = ev.policies[ev.statistics.reference].result;
  int best = -1, worst = -1;
  for (Eigen::Index e = 0; e < ref.cost.size(); ++e) {
    if (ref.diverged[e] || !std::isfinite(ref.cost[e])) continue;
    if (best < 0 || ref.cost[e] < ref.cost[best]) best = static_cast<int>(e);
    if (worst < 0 || ref.cost[e] > ref.cost[worst]) worst = static_cast<int>(e);
  }
  std::vector<ChosenEpisode> out;
  for (const TrajectoryChoice& c : choices) {
    int e = c.episode;
    std::string label = std::to_string(c.episode);
    if (c.kind != TrajectoryChoice::kIndex) {
      label = c.kind == TrajectoryChoice::kBest ? "best" : "worst";
      e = c.kind == TrajectoryChoice::kBest ? best : worst;
      if (e < 0) {
        std::fprintf(stderr, "wcs: warning: --trajectories: no %s episode: %s diverged in every episode\n", label.c_str(),
                     ev.reference().c_str());
        continue;
      }
      label += " of " + ev.reference();
    }
    auto it = std::find_if(out.begin(), out.end(), [&](const ChosenEpisode& x) { return x.episode == e; });
    if (it != out.end()) it->label += ", " + label;
    else out.push_back({e, label});
  }
  return out;
}

std::vector<EpisodeTrajectories> RecordTrajectories(const rl::System& system, const policy::AllocationPolicy* first,
                                                    const std::vector<std::string>& names, const rl::Evaluation& ev,
                                                    const std::vector<ChosenEpisode>& chosen) {
  std::vector<std::unique_ptr<policy::AllocationPolicy>> made;
  std::vector<const policy::AllocationPolicy*> all;
  if (first) all.push_back(first);
  for (const std::string& name : names) {
    made.push_back(rl::PolicyRegistry::Global().Make(name, system));
    all.push_back(made.back().get());
  }
  WCS_CHECK(all.size() == ev.policies.size(), "RecordTrajectories: " << all.size() << " policies for an evaluation of " << ev.policies.size());
  std::vector<EpisodeTrajectories> out;
  for (const ChosenEpisode& c : chosen) {
    rl::SimulationOptions o = ev.options;
    o.first_episode = ev.options.first_episode + static_cast<std::uint64_t>(c.episode);
    o.episodes = 1;
    o.threads = 1;
    o.record_trajectory = true;
    o.per_plant = false;
    std::vector<rl::SimulationResult> results = rl::SimulateAll(system, all, o);
    EpisodeTrajectories et;
    et.chosen = c;
    for (rl::SimulationResult& r : results) et.trajectories.push_back(std::move(*r.trajectory));
    out.push_back(std::move(et));
  }
  return out;
}

std::string TrajectoryFileName(const std::string& policy, int episode) {
  return "trajectory-" + policy + (episode == 0 ? std::string() : "-episode-" + std::to_string(episode)) + ".csv";
}

void WriteTrajectories(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                       const std::vector<EpisodeTrajectories>& episodes) {
  formats::EnsureDirectory(dir);
  std::ostringstream index;
  index << "choice,episode";
  for (const rl::PolicyEvaluation& pe : ev.policies) index << "," << pe.name << ".cost";
  index << "\n";
  for (const EpisodeTrajectories& et : episodes) {
    index << '"' << et.chosen.label << "\"," << et.chosen.episode;
    for (std::size_t k = 0; k < ev.policies.size(); ++k) {
      const rl::SimulationResult& r = ev.policies[k].result;
      index << "," << (r.diverged[et.chosen.episode] ? std::string("inf") : formats::FormatDouble(r.cost[et.chosen.episode]));
      formats::WriteFileAtomic(dir + "/" + TrajectoryFileName(ev.policies[k].name, et.chosen.episode),
                               formats::TrajectoryCsv(system, et.trajectories[k], ev.options.first_episode + static_cast<std::uint64_t>(et.chosen.episode)));
    }
    index << "\n";
  }
  formats::WriteFileAtomic(dir + "/trajectories.csv", index.str());
}

std::vector<std::string> WriteTrajectories(const std::string& dir, const rl::System& system, const rl::Evaluation& ev) {
  std::vector<std::string> files;
  for (const rl::PolicyEvaluation& pe : ev.policies)
    if (pe.result.trajectory) {
      files.push_back("trajectory-" + pe.name + ".csv");
      formats::WriteFileAtomic(dir + "/" + files.back(),
                               formats::TrajectoryCsv(system, *pe.result.trajectory, ev.options.first_episode));
    }
  return files;
}

void WriteSimulationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev) {
  const rl::SimulationOptions& so = ev.options;
  formats::Json summary;
  summary["wcs_version"] = WCS_VERSION;
  summary["simd_target"] = simd::ActiveName();  // the kernels' instruction set (wcs/common/simd.h)
  summary["command"] = "simulate";
  summary["scenario"] = system.spec().name;
  summary["scenario_hash"] = formats::ScenarioHash(system.spec());
  summary["seed"] = so.seed;
  summary["episodes"] = so.episodes;
  summary["horizon"] = so.horizon;
  formats::Json stats = formats::Json::parse(formats::SimulationJson(ev));
  summary["interval"] = stats["interval"];
  summary["policies"] = stats["policies"];
  summary["results"] = stats["policies"];  // the name before 0.2.0, kept for old readers
  formats::EnsureDirectory(dir);
  formats::WriteFileAtomic(dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  formats::WriteFileAtomic(dir + "/costs.csv", formats::CostsCsv(ev));
  WriteTrajectories(dir, system, ev);
  formats::WriteFileAtomic(dir + "/summary.json", summary.dump(1) + "\n");
}

void WriteEvaluationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                            const std::string& policy_file, const formats::PolicyFileInfo& policy_info,
                            const policy::LearnedPolicy* learned) {
  formats::Json summary;
  summary["wcs_version"] = WCS_VERSION;
  summary["simd_target"] = simd::ActiveName();  // the kernels' instruction set (wcs/common/simd.h)
  summary["command"] = "evaluate";
  summary["scenario"] = system.spec().name;
  summary["scenario_hash"] = formats::ScenarioHash(system.spec());
  summary["seed"] = ev.options.seed;
  if (!policy_file.empty()) {
    summary["policy_file"] = policy_file;
    summary["policy_scenario_hash"] = policy_info.scenario_hash;
    summary["policy_training_seed"] = policy_info.seed;
    if (learned) {
      summary["policy_head"] = policy::ToString(learned->config().head);
      summary["action"]["mode"] = policy::ToString(learned->action_mode());
      if (learned->action_std() > 0) summary["action"]["std"] = learned->action_std();
    }
  }
  summary["evaluation"] = formats::Json::parse(formats::EvaluationJson(ev, "control-aware"));
  formats::EnsureDirectory(dir);
  formats::WriteFileAtomic(dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  formats::WriteFileAtomic(dir + "/eval.csv", formats::EvaluationCsv(ev));
  WriteTrajectories(dir, system, ev);
  formats::WriteFileAtomic(dir + "/summary.json", summary.dump(1) + "\n");
}

}  // namespace wcs::studies

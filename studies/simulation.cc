#include "wcs/studies/simulation.h"

#include "formats/json.h"
#include "wcs/formats/output.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/version.h"

namespace wcs::studies {

const std::vector<std::string> kSimulationFiles = {"costs.csv", "summary.json", "scenario.yaml"};
const std::vector<std::string> kEvaluationFiles = {"eval.csv", "summary.json", "scenario.yaml"};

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
                            const std::string& policy_file, const formats::PolicyFileInfo& policy_info) {
  formats::Json summary;
  summary["wcs_version"] = WCS_VERSION;
  summary["command"] = "evaluate";
  summary["scenario"] = system.spec().name;
  summary["scenario_hash"] = formats::ScenarioHash(system.spec());
  summary["seed"] = ev.options.seed;
  if (!policy_file.empty()) {
    summary["policy_file"] = policy_file;
    summary["policy_scenario_hash"] = policy_info.scenario_hash;
    summary["policy_training_seed"] = policy_info.seed;
  }
  summary["evaluation"] = formats::Json::parse(formats::EvaluationJson(ev, "control-aware"));
  formats::EnsureDirectory(dir);
  formats::WriteFileAtomic(dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  formats::WriteFileAtomic(dir + "/eval.csv", formats::EvaluationCsv(ev));
  WriteTrajectories(dir, system, ev);
  formats::WriteFileAtomic(dir + "/summary.json", summary.dump(1) + "\n");
}

}  // namespace wcs::studies

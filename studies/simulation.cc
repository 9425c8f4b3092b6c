#include "wcs/studies/simulation.h"

#include "wcs/formats/output.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/version.h"

namespace wcs::studies {

const std::vector<std::string> kSimulationFiles = {"costs.csv", "summary.json", "scenario.yaml"};
const std::vector<std::string> kEvaluationFiles = {"eval.csv", "summary.json", "scenario.yaml"};

void WriteSimulationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev) {
  using formats::JsonString;
  const rl::SimulationOptions& so = ev.options;
  const bool many = ev.policies.size() > 1;
  const std::string summary = "{\"wcs_version\": " + JsonString(WCS_VERSION) + ", \"command\": \"simulate\", \"scenario\": " +
                              JsonString(system.spec().name) + ", \"scenario_hash\": " +
                              JsonString(formats::ScenarioHash(system.spec())) + ", \"seed\": " + std::to_string(so.seed) +
                              ", \"episodes\": " + std::to_string(so.episodes) + ", \"horizon\": " +
                              std::to_string(so.horizon) + ", \"results\": " + (many ? "" : "[") +
                              formats::SimulationJson(ev) + (many ? "" : "]") + "}\n";
  formats::EnsureDirectory(dir);
  formats::WriteFileAtomic(dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  formats::WriteFileAtomic(dir + "/costs.csv", formats::CostsCsv(ev));
  for (const rl::PolicyEvaluation& pe : ev.policies)
    if (pe.result.trajectory)
      formats::WriteFileAtomic(dir + "/trajectory-" + pe.name + ".csv", formats::TrajectoryCsv(system, *pe.result.trajectory));
  formats::WriteFileAtomic(dir + "/summary.json", summary);
}

void WriteEvaluationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                            const std::string& policy_file, const formats::PolicyFileInfo& policy_info) {
  using formats::JsonString;
  std::string summary = "{\"wcs_version\": \"" WCS_VERSION "\", \"command\": \"evaluate\", \"scenario\": " +
                        JsonString(system.spec().name) + ", \"scenario_hash\": " +
                        JsonString(formats::ScenarioHash(system.spec())) + ", \"seed\": " + std::to_string(ev.options.seed);
  if (!policy_file.empty())
    summary += ", \"policy_file\": " + JsonString(policy_file) + ", \"policy_scenario_hash\": " +
               JsonString(policy_info.scenario_hash) + ", \"policy_training_seed\": " + std::to_string(policy_info.seed);
  summary += ", \"evaluation\": " + formats::EvaluationJson(ev, "control-aware") + "}\n";
  formats::EnsureDirectory(dir);
  formats::WriteFileAtomic(dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  formats::WriteFileAtomic(dir + "/eval.csv", formats::EvaluationCsv(ev));
  formats::WriteFileAtomic(dir + "/summary.json", summary);
}

}  // namespace wcs::studies

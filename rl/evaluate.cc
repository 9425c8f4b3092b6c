#include "wcs/rl/evaluate.h"

#include <cmath>

#include "wcs/common/check.h"

namespace wcs::rl {

const PolicyEvaluation* Evaluation::Find(const std::string& name) const {
  for (const auto& pe : policies)
    if (pe.name == name) return &pe;
  return nullptr;
}

int ReferenceIndex(const std::vector<std::string>& names, const std::string& reference) {
  const std::string wanted = reference.empty() ? "control-aware" : reference;
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == wanted || PolicyResultName(names[k]) == wanted) return static_cast<int>(k);
  WCS_REQUIRE(reference.empty(), "--reference: expected one of the evaluated policies, got '" << reference << "'");
  return 0;
}

Statistics EvaluationStatistics(const Evaluation& ev, int reference, const StatisticsOptions& stats) {
  std::vector<Vector> costs;
  std::vector<std::vector<unsigned char>> diverged;
  for (const PolicyEvaluation& pe : ev.policies) {
    costs.push_back(pe.result.cost);
    diverged.push_back(pe.result.diverged);
  }
  return ComputeStatistics(costs, diverged, reference, stats);
}

Evaluation EvaluatePolicies(const System& system, const std::vector<const policy::AllocationPolicy*>& policies,
                            const SimulationOptions& options, const std::string& reference,
                            const StatisticsOptions& stats) {
  Evaluation ev;
  ev.options = options;
  for (const PlantModel& pm : system.plants()) ev.plant_names.push_back(pm.name);
  std::vector<SimulationResult> results = SimulateAll(system, policies, options);
  for (std::size_t k = 0; k < policies.size(); ++k) {
    PolicyEvaluation pe;
    pe.name = policies[k]->name();
    pe.result = std::move(results[k]);
    pe.summary = Summarise(pe.result.cost, pe.result.diverged);
    ev.policies.push_back(std::move(pe));
  }
  const auto& ref = ev.policies.front().result;
  for (const auto& pe : ev.policies) {
    double wins = 0.0;
    int n = 0;
    for (int e = 0; e < options.episodes; ++e) {
      const double a = ref.cost[e], b = pe.result.cost[e];
      if (!std::isfinite(a) && !std::isfinite(b)) continue;
      ++n;
      wins += a < b ? 1.0 : a == b ? 0.5 : 0.0;
    }
    ev.wins.push_back(n ? wins / n : 0.5);
  }
  std::vector<std::string> names;
  for (const auto& pe : ev.policies) names.push_back(pe.name);
  StatisticsOptions so = stats;
  so.seed = options.seed;
  so.threads = options.threads;
  ev.statistics = EvaluationStatistics(ev, ReferenceIndex(names, reference), so);
  return ev;
}

Evaluation EvaluateNamedPolicies(const System& system, const policy::AllocationPolicy* first,
                                 const std::vector<std::string>& names, const SimulationOptions& options,
                                 const PolicyRegistry& registry, const std::string& reference,
                                 const StatisticsOptions& stats) {
  std::vector<std::unique_ptr<policy::AllocationPolicy>> made;
  std::vector<const policy::AllocationPolicy*> all;
  if (first) all.push_back(first);
  for (const std::string& name : names) {
    made.push_back(registry.Make(name, system));
    all.push_back(made.back().get());
  }
  return EvaluatePolicies(system, all, options, reference, stats);
}

}  // namespace wcs::rl

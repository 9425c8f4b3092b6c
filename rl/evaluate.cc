#include "wcs/rl/evaluate.h"

#include <cmath>

namespace wcs::rl {

const PolicyEvaluation* Evaluation::Find(const std::string& name) const {
  for (const auto& pe : policies)
    if (pe.name == name) return &pe;
  return nullptr;
}

Evaluation EvaluatePolicies(const System& system, const std::vector<const policy::AllocationPolicy*>& policies,
                            const SimulationOptions& options) {
  Evaluation ev;
  ev.options = options;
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
  return ev;
}

Evaluation EvaluateNamedPolicies(const System& system, const policy::AllocationPolicy* first,
                                 const std::vector<std::string>& names, const SimulationOptions& options,
                                 const PolicyRegistry& registry) {
  std::vector<std::unique_ptr<policy::AllocationPolicy>> made;
  std::vector<const policy::AllocationPolicy*> all;
  if (first) all.push_back(first);
  for (const std::string& name : names) {
    made.push_back(registry.Make(name, system));
    all.push_back(made.back().get());
  }
  return EvaluatePolicies(system, all, options);
}

}  // namespace wcs::rl

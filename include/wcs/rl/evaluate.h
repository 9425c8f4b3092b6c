#pragma once
// Evaluation of several allocation policies on common random numbers: every policy runs the same
// episodes with the same draws (initial states, fading, observation noise, packets, process
// noise), so per-episode differences measure the policies alone.

#include <string>
#include <vector>

#include "wcs/policy/policy.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/simulate.h"
#include "wcs/rl/statistics.h"

namespace wcs::rl {

struct PolicyEvaluation {
  std::string name;
  SimulationResult result;
  CostSummary summary;
};

struct Evaluation {
  SimulationOptions options;
  std::vector<PolicyEvaluation> policies;  ///< the first is the one the others are compared with
  /// wins[j]: fraction of episodes where policies[0] costs strictly less than policies[j], ties
  /// counting one half. An episode is skipped only when both costs are non-finite; when one is
  /// (a diverged episode, +inf), the finite one wins. 0.5 when every episode is skipped; wins[0] =
  /// 0.5.
  std::vector<double> wins;
  /// The heavy-tail statistics of every policy and the paired comparisons against
  /// policies[statistics.reference] (ComputeStatistics on the policies' costs, bootstrap seed =
  /// options.seed).
  Statistics statistics;
  std::vector<std::string> plant_names;  ///< the scenario's plants, for the per-plant breakdown
  const std::string& reference() const { return policies[statistics.reference].name; }

  /// The evaluation of the policy named `name`, or nullptr.
  const PolicyEvaluation* Find(const std::string& name) const;
};

/// The reference of the paired statistics: the policy named `reference` when given (InputError
/// when no policy has that name), else "control-aware" when evaluated, else the first.
int ReferenceIndex(const std::vector<std::string>& names, const std::string& reference);

/// Simulates every policy with the same options (so on the same random draws, drawn once:
/// SimulateAll), summarises each, computes the win rates of the first against every other and
/// the statistics (`stats`, its seed and threads replaced by options.seed and options.threads)
/// against the reference chosen by ReferenceIndex(names, reference).
Evaluation EvaluatePolicies(const System& system, const std::vector<const policy::AllocationPolicy*>& policies,
                            const SimulationOptions& options, const std::string& reference = {},
                            const StatisticsOptions& stats = {});

/// EvaluatePolicies of `first` (when given, e.g. a trained policy: it is then the one compared)
/// followed by the policies named in `names`, made by `registry`.
Evaluation EvaluateNamedPolicies(const System& system, const policy::AllocationPolicy* first,
                                 const std::vector<std::string>& names, const SimulationOptions& options,
                                 const PolicyRegistry& registry = PolicyRegistry::Global(),
                                 const std::string& reference = {}, const StatisticsOptions& stats = {});

/// The statistics of an evaluation's policies again, e.g. against another reference.
Statistics EvaluationStatistics(const Evaluation& ev, int reference, const StatisticsOptions& stats);

}  // namespace wcs::rl

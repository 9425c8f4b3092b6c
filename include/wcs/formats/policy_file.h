#pragma once
// policy.json: a learned policy with everything needed to use it again.

#include <cstdint>
#include <memory>
#include <string>

#include "wcs/policy/learned_policy.h"
#include "wcs/rl/environment.h"

namespace wcs::formats {

/// 64-bit FNV-1a hash (hex) of the scenario's physics: the resolved scenario with the seed and the
/// train/test sizes left out, so a policy can be evaluated with another seed or horizon but not on
/// other plants.
std::string ScenarioHash(const rl::ScenarioSpec& spec);

/// Metadata written beside the weights.
struct PolicyFileInfo {
  std::string scenario_name;
  std::string scenario_hash;
  std::uint64_t seed = 0;
  int iterations = 0;
  /// The average-power constraint it was trained under (learner.constraint.average_power);
  /// 0: none (the key is then not written).
  double average_power = 0.0;
  /// The exploration std of the Gaussian-softmax logits at the end of training (learner
  /// exploration_std, final value): the sigma of sampled actions (`--action sample`). 0: unknown
  /// (not written; files before 0.2.0 and Dirichlet policies, whose spread is in alpha).
  double exploration_std = 0.0;
};

/// The policy as JSON text (deterministic: the same policy gives the same bytes). Holds the head
/// ("head": "gaussian-softmax" or "dirichlet"; a file without the key is gaussian-softmax).
std::string PolicyJson(const policy::LearnedPolicy& policy, const PolicyFileInfo& info);

/// Reads a policy file for `system`. Throws wcs::InputError naming the file and the key for a
/// truncated or malformed file, a different format or version, a policy whose shape does not fit
/// the system, or (unless allow_other_scenario) a scenario hash that differs.
std::unique_ptr<policy::LearnedPolicy> LoadPolicy(const std::string& path, const rl::System& system,
                                                  bool allow_other_scenario, PolicyFileInfo* info = nullptr);

}  // namespace wcs::formats

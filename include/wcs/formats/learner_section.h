#pragma once
// The `learner:` section of a scenario file: options of REINFORCE and of the policy network.

#include <string>

#include <yaml-cpp/yaml.h>

#include "wcs/formats/scenario_file.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/reinforce.h"

namespace wcs::formats {

/// Everything `wcs train` needs besides the scenario.
struct LearnerSpec {
  rl::TrainOptions train;
  policy::LearnedPolicyConfig policy;
  bool horizon_is_test = true;  ///< train on the scenario's test horizon (the tuned default)
};

/// The tuned defaults (docs/reproducing-the-paper.md) or the paper's literal settings.
LearnerSpec TunedLearner();
LearnerSpec PaperLearner(bool pretrain);

/// Reads the optional `learner:` map of a scenario file over `base`. Errors are wcs::InputError
/// "FILE:LINE: learner.KEY: ...". A missing section leaves `base` as it is. The section is always
/// validated; with `apply` false it is not applied (the paper preset ignores tuned overrides).
LearnerSpec ParseLearner(const std::string& path, const LearnerSpec& base, bool apply = true);
/// Same, from a loaded (composed) scenario: the `learner:` section of its tree, with base files
/// and --set overrides applied; messages name the file and line, or the --set, of the value.
LearnerSpec ParseLearner(const LoadedScenario& scenario, const LearnerSpec& base, bool apply = true);

/// The learner as YAML (the `learner:` map), written beside results.
std::string LearnerYaml(const LearnerSpec& spec);

}  // namespace wcs::formats

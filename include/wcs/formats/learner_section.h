#pragma once
// The `learner:` section of a scenario file: options of REINFORCE and of the policy network.

#include <string>

#include "wcs/formats/scenario_file.h"
#include "wcs/rl/presets.h"

namespace wcs::formats {

/// Reads the optional `learner:` map of a loaded (composed) scenario over `base` (a preset of
/// wcs/rl/presets.h): the section of its tree, with base files and --set overrides applied.
/// Errors are wcs::InputError "FILE:LINE: learner.KEY: ..." (or the --set of the value). A missing
/// section leaves `base` as it is. The section is always validated; with `apply` false it is not
/// applied (the paper preset ignores tuned overrides).
rl::LearnerSpec ParseLearner(const LoadedScenario& scenario, const rl::LearnerSpec& base, bool apply = true);

/// The learner as YAML (the `learner:` map), written beside results.
std::string LearnerYaml(const rl::LearnerSpec& spec);

}  // namespace wcs::formats

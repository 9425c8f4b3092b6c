#pragma once
// The fixed allocation policies by name, including the model-based one that needs the System.

#include <memory>
#include <string>
#include <vector>

#include "wcs/policy/policy.h"
#include "wcs/rl/environment.h"

namespace wcs::rl {

/// "equal", "control-aware", "myopic-optimal".
std::vector<std::string> BaselinePolicyNames();

/// Makes a baseline by name; throws wcs::InputError naming the valid ones otherwise.
/// `myopic-optimal` is built from the system's discretised (linearised) plants, gains and costs.
std::unique_ptr<policy::AllocationPolicy> MakeBaselinePolicy(const std::string& name, const System& system);

}  // namespace wcs::rl

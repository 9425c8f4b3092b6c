#include "wcs/rl/baseline_policies.h"

#include "wcs/common/check.h"
#include "wcs/policy/baselines.h"
#include "wcs/policy/myopic_optimal.h"

namespace wcs::rl {

std::vector<std::string> BaselinePolicyNames() { return {"equal", "control-aware", "myopic-optimal"}; }

std::unique_ptr<policy::AllocationPolicy> MakeBaselinePolicy(const std::string& name, const System& system) {
  if (name == "equal") return std::make_unique<policy::EqualPolicy>(system.layout());
  if (name == "control-aware") return std::make_unique<policy::ControlAwarePolicy>(system.layout());
  if (name == "myopic-optimal") {
    std::vector<policy::MyopicPlant> plants;
    for (const PlantModel& pm : system.plants())
      plants.push_back(policy::MakeMyopicPlant(pm.discretisation.A, pm.discretisation.B, pm.K, pm.cost_Q));
    return std::make_unique<policy::MyopicOptimalPolicy>(system.layout(), std::move(plants));
  }
  throw InputError("unknown policy '" + name + "': expected one of equal, control-aware, myopic-optimal");
}

}  // namespace wcs::rl

#include "wcs/policy/policy.h"

#include "wcs/common/check.h"
#include "wcs/policy/baselines.h"

namespace wcs::policy {

std::vector<std::string> BaselineNames() { return {"equal", "control-aware"}; }

std::unique_ptr<AllocationPolicy> MakeBaseline(const std::string& name, const SystemLayout& layout) {
  if (name == "equal") return std::make_unique<EqualPolicy>(layout);
  if (name == "control-aware") return std::make_unique<ControlAwarePolicy>(layout);
  throw InputError("unknown policy '" + name + "': expected one of equal, control-aware");
}

}  // namespace wcs::policy

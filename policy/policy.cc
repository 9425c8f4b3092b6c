#include "wcs/policy/policy.h"

#include "wcs/common/check.h"
#include "wcs/policy/baselines.h"

namespace wcs::policy {

void CheckChannels(const SystemLayout& layout, const Eigen::Ref<const Matrix>& p, const std::string& who) {
  if (!layout.scheduled()) return;
  for (Eigen::Index e = 0; e < p.cols(); ++e) {
    int on = 0;
    for (Eigen::Index i = 0; i < p.rows(); ++i) on += p(i, e) > 0.0 ? 1 : 0;
    WCS_CHECK(on <= layout.channels, who << " gave power to " << on << " plants in column " << e << ", but channel.channels = "
                                         << layout.channels << " allows at most " << layout.channels
                                         << " (a policy bug: a scheduling policy leaves all other plants at p = 0)");
  }
}

std::vector<std::string> BaselineNames() { return {"equal", "control-aware"}; }

std::unique_ptr<AllocationPolicy> MakeBaseline(const std::string& name, const SystemLayout& layout) {
  if (name == "equal") return std::make_unique<EqualPolicy>(layout);
  if (name == "control-aware") return std::make_unique<ControlAwarePolicy>(layout);
  throw InputError("unknown policy '" + name + "': expected one of equal, control-aware");
}

}  // namespace wcs::policy

// The evaluation of the water-filling policies (myopic-optimal and max-weight, batched across the
// episodes of a work unit by MyopicOptimalPolicy::WaterFillColumns) gives the same costs, bit for
// bit, on one and two threads and on every kernel target the CPU runs.

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "wcs/rl/policy_registry.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/simulate.h"
#include "tests/support/simd_targets.h"

namespace wcs::rl {
namespace {

class WaterFillEvaluationOnEveryTarget : public wcs::testing::OnEveryTarget {};
WCS_INSTANTIATE_ON_EVERY_TARGET(WaterFillEvaluationOnEveryTarget);

std::vector<SimulationResult> Evaluate(const System& sys, int threads) {
  std::vector<std::unique_ptr<policy::AllocationPolicy>> made;
  std::vector<const policy::AllocationPolicy*> all;
  for (const char* name : {"equal", "myopic-optimal", "max-weight"}) {
    made.push_back(MakePolicy(name, sys));
    all.push_back(made.back().get());
  }
  SimulationOptions o;
  o.episodes = 300;  // three work units, the last one partial (not a multiple of the lanes)
  o.horizon = 30;
  o.seed = 4;
  o.threads = threads;
  return SimulateAll(sys, all, o);
}

void ExpectSameCosts(const std::vector<SimulationResult>& a, const std::vector<SimulationResult>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].cost.size(), b[k].cost.size());
    EXPECT_EQ(std::memcmp(a[k].cost.data(), b[k].cost.data(), a[k].cost.size() * sizeof(double)), 0) << what << ", policy " << k;
    EXPECT_EQ(std::memcmp(a[k].power.data(), b[k].power.data(), a[k].power.size() * sizeof(double)), 0) << what << ", policy " << k;
  }
}

TEST_P(WaterFillEvaluationOnEveryTarget, GivesTheSameCostsOnAnyThreadCountAndTarget) {
  for (int m : {10, 3}) {
    const System sys(PaperScenario(PaperExperiment::kNoisy, m));
    const std::vector<SimulationResult> one = Evaluate(sys, 1), two = Evaluate(sys, 2);
    const std::string where = "m " + std::to_string(m) + " on " + simd::Name(GetParam());
    ExpectSameCosts(one, two, where + ": 1 against 2 threads");
    simd::OverrideForTesting(simd::Target::kScalar);  // the per-column water-filling
    const std::vector<SimulationResult> scalar = Evaluate(sys, 2);
    simd::OverrideForTesting(GetParam());
    ExpectSameCosts(one, scalar, where + " against scalar");
    EXPECT_NE(one[0].cost, one[1].cost) << where;  // the policies differ
  }
}

}  // namespace
}  // namespace wcs::rl

// Scenario files: the control side's keys (input_limits, observation.estimator, channel.delay;
// docs/scenario-format.md) read into the spec, round-trip through the resolved scenario, leave
// the resolved text (and so the hash) of scenarios without them unchanged, and reject bad values
// with one line naming the file, line and key. The simulation summary reports saturation.

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"

namespace wcs::formats {
namespace {

using Eigen::MatrixXd;
using wcs::testing::SourcePath;

const char* kHead = R"(sample_period: 0.1
power_budget: 2
)";

std::string ErrorOf(const std::string& text) {
  try {
    BuildSystem(ParseScenario(text, "x.yaml"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ControlOptionsFile, InputLimitsComeFromThePlantOrPlantDefaultsAsOneRowPerInput) {
  const LoadedScenario s = ParseScenario(std::string(kHead) + R"(plant_defaults:
  input_limits: [-2, 3]
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: linear, Ac: [[0, 1], [1, 0]], Bc: [[1, 0], [0, 1]]}
  - {name: c, model: linear, Ac: [[0, 1], [1, 0]], Bc: [[1, 0], [0, 1]], input_limits: [[-1, 1], [-4, 0.5]]}
)", "x.yaml");
  MatrixXd a(1, 2), b(2, 2), c(2, 2);
  a << -2, 3;
  b << -2, 3, -2, 3;
  c << -1, 1, -4, 0.5;
  EXPECT_EQ(s.spec.plants[0].input_limits, a);
  EXPECT_EQ(s.spec.plants[1].input_limits, b);
  EXPECT_EQ(s.spec.plants[2].input_limits, c);
  const rl::ScenarioSpec back = ParseScenario(ResolvedScenarioYaml(s.spec), "r.yaml").spec;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(back.plants[i].input_limits, s.spec.plants[i].input_limits) << i;
}

TEST(ControlOptionsFile, EstimatorAndDelayAreReadAndRoundTrip) {
  const LoadedScenario s = ParseScenario(std::string(kHead) + R"(plants:
  - {name: a, model: scalar, alpha: 1}
observation: {state_variance: 0.2, controller_uses_observation: true, estimator: kalman}
channel: {delay: 1}
)", "x.yaml");
  EXPECT_EQ(s.spec.estimator, rl::Estimator::kKalman);
  EXPECT_EQ(s.spec.channel_delay, 1);
  const rl::ScenarioSpec back = ParseScenario(ResolvedScenarioYaml(s.spec), "r.yaml").spec;
  EXPECT_EQ(back.estimator, rl::Estimator::kKalman);
  EXPECT_EQ(back.channel_delay, 1);
  EXPECT_NE(ScenarioHash(back), ScenarioHash(ParseScenario(std::string(kHead) + R"(plants:
  - {name: a, model: scalar, alpha: 1}
observation: {state_variance: 0.2, controller_uses_observation: true}
)", "y.yaml").spec));
}

TEST(ControlOptionsFile, ScenariosWithoutTheOptionsResolveAsBefore) {
  // Written only when set: the resolved text of a scenario has none of the new keys, and
  // spelling out the defaults gives the same text (so the same hash).
  const rl::ScenarioSpec noisy = LoadScenario(SourcePath("scenarios/paper-noisy.yaml")).spec;
  const std::string text = ResolvedScenarioYaml(noisy);
  EXPECT_EQ(text.find("input_limits"), std::string::npos);
  EXPECT_EQ(text.find("estimator"), std::string::npos);
  EXPECT_EQ(text.find("channel"), std::string::npos);
  const rl::ScenarioSpec spelled =
      LoadScenario(SourcePath("scenarios/paper-noisy.yaml"), {"observation.estimator=none", "channel.delay=0"}).spec;
  EXPECT_EQ(ResolvedScenarioYaml(spelled), text);
}

TEST(ControlOptionsFile, BadValuesNameTheFileLineAndKey) {
  EXPECT_EQ(ErrorOf(std::string(kHead) + "plants:\n  - {name: a, model: scalar, alpha: 1, input_limits: [1, -1]}\n"),
            "x.yaml:4: plants[0].input_limits: expected limits [lo, hi] with lo < hi, got [1, -1]");
  EXPECT_EQ(ErrorOf(std::string(kHead) + "plants:\n  - {name: a, model: scalar, alpha: 1, input_limits: 3}\n"),
            "x.yaml:4: plants[0].input_limits: expected [lo, hi] or one row [lo, hi] per input (plant 'a' has 1 input), "
            "got a single number");
  EXPECT_EQ(ErrorOf(std::string(kHead) + "plants:\n  - {name: a, model: scalar, alpha: 1}\nchannel: {delay: 3}\n"),
            "x.yaml:5: channel.delay: expected an integer in [0, 1], got 3");
  EXPECT_EQ(ErrorOf(std::string(kHead) + "plants:\n  - {name: a, model: scalar, alpha: 1}\n"
                                         "observation: {state_variance: 0.1, estimator: kalman}\n"),
            "x.yaml:5: observation.estimator: expected none because observation.controller_uses_observation is false "
            "(the controller sees the true state), got kalman");
  EXPECT_NE(ErrorOf(std::string(kHead) + "plants:\n  - {name: a, model: scalar, alpha: 1}\n"
                                         "observation: {estimator: luenberger}\n")
                .find("x.yaml:5: observation.estimator: expected one of none, kalman"),
            std::string::npos);
}

TEST(ControlOptionsFile, TheSimulationSummaryReportsTheClippedShareOnlyWithLimits) {
  for (bool limits : {false, true}) {
    const LoadedScenario s = ParseScenario(std::string(kHead) + "plants:\n  - {name: a, model: scalar, alpha: 2" +
                                               (limits ? ", input_limits: [-1, 1]" : "") + "}\n",
                                           "x.yaml");
    const rl::System sys = BuildSystem(s);
    rl::SimulationOptions o;
    o.episodes = 50;
    o.horizon = 10;
    const rl::Evaluation ev = rl::EvaluateNamedPolicies(sys, nullptr, {"equal"}, o);
    const nlohmann::json j = nlohmann::json::parse(SimulationJson(ev))["policies"][0];
    const std::string table = SimulationTable(sys, ev);
    if (!limits) {
      EXPECT_FALSE(j.contains("saturation"));
      EXPECT_EQ(table.find("clipped"), std::string::npos);
      continue;
    }
    const auto& sat = ev.policies[0].result.saturation;
    ASSERT_TRUE(sat);
    EXPECT_EQ(j["saturation"]["clipped"].get<long long>(), sat->clipped);
    EXPECT_EQ(j["saturation"]["applied"].get<long long>(), 500);
    EXPECT_DOUBLE_EQ(j["saturation"]["fraction"].get<double>(), sat->clipped / 500.0);
    EXPECT_GT(sat->clipped, 0);
    EXPECT_NE(table.find("inputs clipped by input_limits: equal "), std::string::npos) << table;
    EXPECT_NE(nlohmann::json::parse(EvaluationJson(ev, "equal"))["policies"][0].dump().find("\"saturation\""),
              std::string::npos);
  }
}

}  // namespace
}  // namespace wcs::formats

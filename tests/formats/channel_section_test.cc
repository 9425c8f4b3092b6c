// The scenario file's channel: section (docs/scenario-format.md#channel): every key reaches the
// spec (per-plant numbers and lists, rate as the plants' fading_rate, a layout as its gains,
// recomputed here from channel::MakeLayout), the resolved scenario reads back to the same
// resolved text, and a scenario without channel: resolves without the section.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/channel/channel_model.h"
#include "wcs/common/check.h"
#include "wcs/formats/scenario_file.h"

namespace wcs::formats {
namespace {

using wcs::testing::SourcePath;

const char* kPlants = R"(sample_period: 0.1
power_budget: 2
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
  - {name: c, model: scalar, alpha: 1.5}
)";

rl::ScenarioSpec Parse(const std::string& channel) { return ParseScenario(kPlants + channel, "x.yaml").spec; }

TEST(ChannelSection, EveryKeyReachesTheSpec) {
  const rl::ScenarioSpec s = Parse(R"y(channel:
  fading:
    model: gauss-markov
    rate: [1, 2, 4]
    correlation: [0.1, 0.5, 0.9]
    shadowing_db: 3
    distance: 2
    path_loss_exponent: 3.5
  success: {model: sinr-threshold, threshold: 2, noise: 0.25}
  interference:
    gains: [[0, 0.1, 0.2], [0.3, 0, 0.4], [0.5, 0.6, 0]]
)y");
  const channel::ChannelModel& c = s.channel;
  EXPECT_EQ(c.fading, channel::FadingModel::kGaussMarkov);
  EXPECT_EQ(s.plants[0].fading_rate, 1.0);
  EXPECT_EQ(s.plants[2].fading_rate, 4.0);
  EXPECT_EQ(c.correlation, (std::vector<double>{0.1, 0.5, 0.9}));
  EXPECT_EQ(c.shadowing_db, 3.0);
  EXPECT_EQ(c.distance, (std::vector<double>{2, 2, 2}));
  EXPECT_EQ(c.path_loss_exponent, 3.5);
  EXPECT_EQ(c.success, channel::SuccessModel::kSinrThreshold);
  EXPECT_EQ(c.threshold, 2.0);
  EXPECT_EQ(c.noise, 0.25);
  EXPECT_EQ(c.interference(1, 2), 0.4);
  EXPECT_EQ(c.interference(2, 0), 0.5);
}

TEST(ChannelSection, ALayoutIsResolvedIntoItsGains) {
  const rl::ScenarioSpec s = Parse(R"y(channel:
  fading: {distance: [1, 2, 3], path_loss_exponent: 2.5}
  success: {model: expression, expression: "1 - exp(-h*p/(1 + interference))"}
  interference: {layout: {area: 5, seed: 11}}
)y");
  const Eigen::MatrixXd want =
      channel::LayoutGains(channel::MakeLayout(3, 5.0, 11, {1, 2, 3}), 2.5);
  EXPECT_EQ(s.channel.interference, want);
  EXPECT_EQ(s.channel.expression, "1 - exp(-h*p/(1 + interference))");
}

TEST(ChannelSection, ExampleScenariosReadBackFromTheirResolvedText) {
  for (const char* f : {"gauss-markov", "shadowing", "sinr", "interference", "success-expression"}) {
    SCOPED_TRACE(f);
    const LoadedScenario sc = LoadScenario(SourcePath(std::string("scenarios/") + f + ".yaml"));
    EXPECT_FALSE(sc.spec.channel.IsPaperChannel());
    const std::string text = ResolvedScenarioYaml(sc.spec);
    EXPECT_NE(text.find("channel:"), std::string::npos);
    const LoadedScenario back = ParseScenario(text, "resolved.yaml");
    EXPECT_EQ(ResolvedScenarioYaml(back.spec), text);
  }
  const LoadedScenario paper = LoadScenario(SourcePath("scenarios/paper-noisy.yaml"));
  EXPECT_TRUE(paper.spec.channel.IsPaperChannel());
  EXPECT_EQ(ResolvedScenarioYaml(paper.spec).find("channel:"), std::string::npos);
}

}  // namespace
}  // namespace wcs::formats

// `wcs dp` and the `dp` policy through the command line: the table it writes runs as
// --policy dp:FILE in simulate and evaluate (and as --reference), and what the table or the
// dynamic program cannot serve is exit 2 with one line naming the file or key.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace wcs::testing {
namespace {

using nlohmann::json;

std::string Scenario(const std::string& name) { return "'" + SourcePath("scenarios/" + name + ".yaml") + "'"; }

TEST(DpCli, TheTableOfWcsDpRunsAsAPolicyInSimulateAndEvaluate) {
  TempDir dir;
  const CommandResult dp = RunWcs("dp " + Scenario("dp2") + " --horizon 4 --nodes 10 --fading-points 3 --noise-points 4 "
                                  "--action-points 5 --out '" + dir.path() + "/t' --json");
  ASSERT_EQ(dp.exit_code, 0) << dp.err;
  const json j = json::parse(dp.out);
  EXPECT_EQ(j["horizon"], 4);
  EXPECT_GT(j["value"].get<double>(), 0.0);
  EXPECT_GT(j["error_bound"].get<double>(), 0.0);
  EXPECT_EQ(j["refinements"].size(), 5u);
  EXPECT_EQ(json::parse(ReadFile(dir.path() + "/t/dp.json"))["value"], j["value"]);
  const std::string table = dir.path() + "/t/dp-table.txt";

  const CommandResult sim = RunWcs("simulate " + Scenario("dp2") + " --policy 'dp:" + table +
                                   ",equal' --horizon 4 --episodes 300 --reference dp --json");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_EQ(json::parse(sim.out)["policies"][0]["policy"], "dp");
  EXPECT_EQ(json::parse(sim.out)["interval"]["reference"], "dp");
  const CommandResult ev = RunWcs("evaluate " + Scenario("dp2") + " --policy 'dp:" + table +
                                  ",myopic-optimal' --horizon 4 --episodes 300 --json");
  EXPECT_EQ(ev.exit_code, 0) << ev.err;

  const CommandResult other_horizon =
      RunWcs("simulate " + Scenario("dp2") + " --policy 'dp:" + table + "' --horizon 5 --episodes 10");
  EXPECT_EQ(other_horizon.exit_code, 2);
  EXPECT_NE(other_horizon.err.find(table + ":8: horizon: the table was computed for 4 steps, the run has 5"),
            std::string::npos) << other_horizon.err;
  const CommandResult other_scenario =
      RunWcs("simulate " + Scenario("dp2") + " --set power_budget=1 --policy 'dp:" + table + "' --horizon 4 --episodes 10");
  EXPECT_EQ(other_scenario.exit_code, 2);
  EXPECT_NE(other_scenario.err.find(": scenario_hash: expected this scenario's"), std::string::npos) << other_scenario.err;
  const CommandResult missing = RunWcs("simulate " + Scenario("dp2") + " --policy 'dp:" + dir.path() + "/none.txt'");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("none.txt: cannot open the dp table"), std::string::npos) << missing.err;
  EXPECT_EQ(RunWcs("simulate " + Scenario("dp2") + " --policy dp:").exit_code, 2);
  EXPECT_EQ(RunWcs("simulate " + Scenario("dp2") + " --policy dp").exit_code, 2);
}

// One plant over Gauss-Markov fading: the value with its bound and the i.i.d. closed form beside
// it, dp.json only (the optimal policy is equal), and the flags of the grid program refused.
TEST(DpCli, OnePlantOverGaussMarkovFadingGivesTheValueAndNoTable) {
  TempDir dir;
  const std::string gm = " --set channel.fading.model=gauss-markov --set channel.fading.correlation=0.9";
  const CommandResult dp = RunWcs("dp " + Scenario("dp1") + gm + " --horizon 10 --out '" + dir.path() + "/g' --json");
  ASSERT_EQ(dp.exit_code, 0) << dp.err;
  const json j = json::parse(dp.out);
  EXPECT_EQ(j["fading"], "gauss-markov");
  EXPECT_EQ(j["correlation"], 0.9);
  EXPECT_EQ(j["optimal_policy"], "equal");
  EXPECT_EQ(j["refinements"].size(), 3u);
  EXPECT_GT(j["value"].get<double>(), j["iid_value"].get<double>());  // runs of bad fading cost more
  EXPECT_LT(j["error_bound"].get<double>(), 1e-4 * j["value"].get<double>());
  EXPECT_EQ(json::parse(ReadFile(dir.path() + "/g/dp.json"))["value"], j["value"]);
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/g/dp-table.txt"));
  const CommandResult box = RunWcs("dp " + Scenario("dp1") + gm + " --box 10");
  EXPECT_EQ(box.exit_code, 2);
  EXPECT_NE(box.err.find("--box: not used with Gauss-Markov fading"), std::string::npos) << box.err;
}

TEST(DpCli, UnsupportedScenariosAreExitTwoNamingTheKey) {
  const CommandResult many = RunWcs("dp " + Scenario("paper-noisy"));
  EXPECT_EQ(many.exit_code, 2);
  EXPECT_NE(many.err.find("paper-noisy.yaml: plants: expected 1 or 2 plants (wcs dp), got 10"), std::string::npos) << many.err;
  const CommandResult noisy = RunWcs("dp " + Scenario("dp2") + " --set observation.state_variance=0.4");
  EXPECT_EQ(noisy.exit_code, 2);
  EXPECT_NE(noisy.err.find("observation.state_variance: expected 0"), std::string::npos) << noisy.err;
  const CommandResult hold = RunWcs("dp " + Scenario("dp1") + " --set loss_action=hold");
  EXPECT_EQ(hold.exit_code, 2);
  EXPECT_NE(hold.err.find("loss_action: expected operating-point"), std::string::npos) << hold.err;
  EXPECT_EQ(RunWcs("dp " + Scenario("dp1") + " --nodes 2").exit_code, 2);
  // The control side's options (docs/model.md): the value function has no state for them.
  const CommandResult delay = RunWcs("dp " + Scenario("dp1") + " --set channel.delay=1");
  EXPECT_EQ(delay.exit_code, 2);
  EXPECT_NE(delay.err.find("dp1.yaml: channel.delay: expected 0"), std::string::npos) << delay.err;
  const CommandResult limits = RunWcs("dp " + Scenario("dp2") + " --set plant_defaults.input_limits=[-5,5]");
  EXPECT_EQ(limits.exit_code, 2);
  EXPECT_NE(limits.err.find("dp2.yaml: plants[0].input_limits: expected none"), std::string::npos) << limits.err;
}

}  // namespace
}  // namespace wcs::testing

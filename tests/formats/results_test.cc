// Result formats: the discretisation JSON and report against the system they describe, and the
// evaluation and simulation JSON against the statistics (nulls for non-finite numbers).

#include "wcs/formats/results.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include "wcs/formats/output.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/simulate.h"

namespace wcs::formats {
namespace {

using nlohmann::json;
using wcs::testing::SourcePath;

void ExpectMatrix(const json& j, const Eigen::MatrixXd& M, const std::string& what) {
  ASSERT_EQ(j.size(), static_cast<std::size_t>(M.rows())) << what;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    ASSERT_EQ(j[r].size(), static_cast<std::size_t>(M.cols())) << what;
    for (Eigen::Index c = 0; c < M.cols(); ++c) EXPECT_EQ(j[r][c].get<double>(), M(r, c)) << what << "(" << r << "," << c << ")";
  }
}

TEST(DiscretisationJson, HoldsEveryPlantsOperatingPointAndMatricesExactly) {
  const rl::System system = BuildSystem(LoadScenario(SourcePath("scenarios/heterogeneous-mix.yaml")));
  const std::string text = DiscretisationJson(system);
  EXPECT_EQ(text.find('\n'), text.size() - 1) << "one line";
  const json j = json::parse(text);
  EXPECT_EQ(j["sample_period"].get<double>(), system.spec().sample_period);
  ASSERT_EQ(j["plants"].size(), static_cast<std::size_t>(system.m()));
  bool nonzero_operating_point = false;
  for (int i = 0; i < system.m(); ++i) {
    const rl::PlantModel& pm = system.plants()[i];
    const json& p = j["plants"][i];
    EXPECT_EQ(p["name"], pm.name);
    EXPECT_EQ(p["model"], pm.plant->model());
    ASSERT_EQ(p["x_star"].size(), static_cast<std::size_t>(pm.n));
    ASSERT_EQ(p["u_star"].size(), static_cast<std::size_t>(pm.q));
    for (int k = 0; k < pm.n; ++k) EXPECT_EQ(p["x_star"][k].get<double>(), pm.x_op[k]);
    for (int k = 0; k < pm.q; ++k) EXPECT_EQ(p["u_star"][k].get<double>(), pm.u_op[k]);
    nonzero_operating_point = nonzero_operating_point || pm.x_op.norm() > 0;
    ExpectMatrix(p["Ac"], pm.linearisation.Ac, pm.name + ".Ac");
    ExpectMatrix(p["Bc"], pm.linearisation.Bc, pm.name + ".Bc");
    ExpectMatrix(p["A"], pm.discretisation.A, pm.name + ".A");
    ExpectMatrix(p["B"], pm.discretisation.B, pm.name + ".B");
    ExpectMatrix(p["K"], pm.K, pm.name + ".K");
  }
  EXPECT_TRUE(nonzero_operating_point) << "the scenario should exercise x* != 0 (the tank)";
}

TEST(DiscretisationText, NamesTheScenarioEveryPlantAndItsMatrices) {
  const rl::System system = BuildSystem(LoadScenario(SourcePath("scenarios/heterogeneous-mix.yaml")));
  const std::string text = DiscretisationText(system);
  EXPECT_EQ(text.rfind("scenario " + system.spec().name + ": " + std::to_string(system.m()) + " plants", 0), 0u) << text;
  for (const rl::PlantModel& pm : system.plants()) EXPECT_NE(text.find("\n  " + pm.name + " (" + pm.plant->model()), std::string::npos);
  EXPECT_NE(text.find("numerical linearisation"), std::string::npos) << "the expression tank";
  EXPECT_NE(text.find("    K (1x4):"), std::string::npos) << "the cart-pole's gain";
}

rl::Evaluation TwoPolicies() {
  rl::Evaluation ev;
  ev.options.episodes = 3;
  ev.options.horizon = 5;
  ev.options.seed = 9;
  for (const char* name : {"learned", "control-aware"}) {
    rl::PolicyEvaluation pe;
    pe.name = name;
    ev.policies.push_back(pe);
  }
  ev.policies[0].summary.mean = 2.5;
  ev.policies[0].summary.std_error = 0.25;
  ev.policies[0].summary.median = 2.0;
  ev.policies[0].summary.std_dev = std::numeric_limits<double>::quiet_NaN();
  ev.policies[0].summary.episodes = 3;
  ev.policies[0].summary.diverged = 1;
  ev.policies[1].summary.mean = 5.0;
  ev.policies[1].summary.episodes = 3;
  ev.wins = {0.5, std::numeric_limits<double>::infinity()};
  return ev;
}

TEST(EvaluationJson, HoldsTheStatisticsRatiosAndWinRatesWithNullForNonFinite) {
  const json j = json::parse(EvaluationJson(TwoPolicies(), "control-aware"));
  EXPECT_EQ(j["episodes"], 3);
  EXPECT_EQ(j["horizon"], 5);
  EXPECT_EQ(j["seed"], 9);
  EXPECT_EQ(j["compared"], "learned");
  EXPECT_EQ(j["ratio_to"], "control-aware");
  const json& p = j["policies"][0];
  EXPECT_EQ(p["policy"], "learned");
  EXPECT_EQ(p["mean"], 2.5);
  EXPECT_EQ(p["std_error"], 0.25);
  EXPECT_TRUE(p["std_dev"].is_null());
  EXPECT_EQ(p["diverged"], 1);
  EXPECT_EQ(p["finite_episodes"], 2);
  EXPECT_EQ(p["ratio"], 0.5);
  EXPECT_EQ(p["win_rate_of_learned"], 0.5);
  EXPECT_TRUE(j["policies"][1]["win_rate_of_learned"].is_null());
  EXPECT_FALSE(json::parse(EvaluationJson(TwoPolicies(), "absent"))["policies"][0].contains("ratio"));
}

TEST(SimulationJson, IsOneObjectWithAPoliciesListForAnyNumberOfPolicies) {
  rl::Evaluation ev = TwoPolicies();
  const json many = json::parse(SimulationJson(ev));
  ASSERT_TRUE(many.is_object());
  EXPECT_EQ(many["seed"], 9);
  ASSERT_EQ(many["policies"].size(), 2u);
  EXPECT_EQ(many["policies"][1]["policy"], "control-aware");
  EXPECT_EQ(many["policies"][1]["mean"], 5.0);
  EXPECT_EQ(many["policies"][0]["seed"], 9);
  EXPECT_TRUE(many["policies"][0]["std_dev"].is_null());
  ev.policies.resize(1);
  ev.wins.resize(1);
  const json one = json::parse(SimulationJson(ev));
  ASSERT_TRUE(one.is_object());
  ASSERT_EQ(one["policies"].size(), 1u);
  for (const char* k : {"policy", "episodes", "horizon", "seed", "mean", "std_error", "median", "std_dev", "diverged",
                        "mean_ci", "quantile_90", "quantile_99", "mean_log_cost", "worst_1pct_share", "paired"})
    EXPECT_TRUE(one["policies"][0].contains(k)) << k;
}

// An evaluation with costs: the statistics fields of both JSON shapes come from ev.statistics.
rl::Evaluation WithCosts() {
  rl::Evaluation ev;
  ev.options.episodes = 4;
  ev.options.seed = 3;
  const std::vector<std::vector<double>> costs = {{1, 2, 3, 10}, {2, 2, 6, 20}};
  for (std::size_t k = 0; k < 2; ++k) {
    rl::PolicyEvaluation pe;
    pe.name = k ? "control-aware" : "mine";
    pe.result.cost = Eigen::Map<const rl::Vector>(costs[k].data(), 4);
    pe.result.diverged.assign(4, 0);
    pe.summary = rl::Summarise(pe.result.cost, pe.result.diverged);
    ev.policies.push_back(pe);
  }
  ev.wins = {0.5, 0.875};
  return ev;
}

TEST(EvaluationJson, HoldsThePairedRatioAgainstTheReferenceAndTheTailStatistics) {
  const json j = json::parse(EvaluationJson(WithCosts(), "control-aware"));
  EXPECT_EQ(j["interval"]["method"], "percentile bootstrap");
  EXPECT_EQ(j["interval"]["reference"], "control-aware");
  const json& p = j["policies"][0];
  EXPECT_EQ(p["paired"]["reference"], "control-aware");
  EXPECT_DOUBLE_EQ(p["paired"]["ratio"].get<double>(), 16.0 / 30.0);
  EXPECT_DOUBLE_EQ(p["paired"]["difference"].get<double>(), -14.0 / 4);
  EXPECT_DOUBLE_EQ(p["paired"]["win_rate"].get<double>(), 0.875);
  EXPECT_DOUBLE_EQ(p["worst_1pct_share"].get<double>(), 10.0 / 16);
  EXPECT_EQ(p["mean_ci"].size(), 2u);
}

TEST(EvaluationTable, NeverCutsAHeader) {
  rl::Evaluation ev = WithCosts();
  ev.policies[0].name = "a-rather-long-policy-name";
  const std::string table = EvaluationTable(ev, "control-aware");
  for (const char* h : {"/control-aware", "wins of a-rather-long-policy-name", "paired /control-aware (95% CI)",
                        "worst 1% share", "diverged"})
    EXPECT_NE(table.find(h), std::string::npos) << h << "\n" << table;
}

// The one trajectory format of simulate, evaluate and reproduce (docs/simulation.md).
TEST(TrajectoryCsv, HasAnEpisodeColumnTheScenariosStateNamesAndOneRowPerStepOfEachEpisode) {
  const rl::System system = BuildSystem(LoadScenario(SourcePath("scenarios/pendulum-expression.yaml")));
  const rl::PlantModel& pm = system.plants()[0];
  const std::string& n = pm.name;
  rl::SimulationOptions o;
  o.episodes = 1;
  o.horizon = 5;
  o.record_trajectory = true;
  const rl::SimulationResult a = rl::Simulate(system, *rl::MakePolicy("equal", system), o);
  o.first_episode = 7;
  const rl::SimulationResult b = rl::Simulate(system, *rl::MakePolicy("equal", system), o);
  const std::string header = TrajectoryCsvHeader(system);
  EXPECT_EQ(header.rfind("episode,step,time," + n + ".theta," + n + ".omega," + n + ".theta_obs," + n + ".omega_obs," + n + ".h," +
                             n + ".h_obs," + n + ".p," + n + ".success," + n + ".torque,",
                         0),
            0u)
      << header;
  EXPECT_EQ(header.substr(header.size() - 12), ",stage_cost\n");
  EXPECT_EQ(TrajectoryStateColumns(pm), (std::vector<std::string>{n + ".theta", n + ".omega"}));
  EXPECT_EQ(TrajectoryCsv(system, *a.trajectory), header + TrajectoryCsvRows(system, *a.trajectory, 0));
  // Two episodes in one file: the header once, then T + 1 rows of each, numbered by the episode.
  const std::string both = header + TrajectoryCsvRows(system, *a.trajectory, 0) + TrajectoryCsvRows(system, *b.trajectory, 7);
  std::vector<std::string> lines;
  for (std::size_t at = 0, next; at < both.size(); at = next + 1) {
    next = both.find('\n', at);
    lines.push_back(both.substr(at, next - at));
  }
  ASSERT_EQ(lines.size(), 1u + 2 * 6);
  const std::size_t columns = std::count(lines[0].begin(), lines[0].end(), ',');
  for (std::size_t k = 1; k < lines.size(); ++k) {
    EXPECT_EQ(static_cast<std::size_t>(std::count(lines[k].begin(), lines[k].end(), ',')), columns) << lines[k];
    const int step = static_cast<int>((k - 1) % 6);
    EXPECT_EQ(lines[k].rfind((k <= 6 ? "0," : "7,") + std::to_string(step) + ",", 0), 0u) << lines[k];
  }
  // Row k = 0: x_0 and the first allocation, no stage cost; row k = T: the final state only.
  EXPECT_EQ(lines[1].back(), ',');
  EXPECT_NE(lines[6].find(FormatDouble(a.trajectory->x(pm.offset, 5))), std::string::npos);
  EXPECT_NE(lines[6].find(",,,,"), std::string::npos) << lines[6];
  EXPECT_NE(lines[12].find(FormatDouble(b.trajectory->stage_cost[4])), std::string::npos);
}

}  // namespace
}  // namespace wcs::formats

// The allocation-policy extension point as a program of one's own uses it: a policy defined here,
// in the test (a re-implementation of control-aware, written from its specification in
// wcs/policy/baselines.h with the same arithmetic), is registered under its own name and then
// runs wherever a built-in policy does: simulation, evaluation with win rates, a sweep, all
// through wcs::app::Main in this process. It must give exactly the numbers of the built-in
// control-aware on the same seed. And the registry itself: names in order, bad names rejected,
// unknown names on the command line a one-line error with exit status 2.

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include "wcs/app/cli.h"
#include "wcs/common/check.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/policy/policy.h"
#include "wcs/rl/evaluate.h"
#include "wcs/rl/policy_registry.h"

namespace wcs::testing {
namespace {

using nlohmann::json;

// Control-aware by its specification: p_i = p_max d_i / sum_j d_j with d_i = sqrt(Q_i) |x_obs_i
// - x*_i| for scalar plants, p_max / m each when every d_i is zero (or the sum is not finite).
// Written for scalar plants only; the scenarios below have nothing else. The sum and the scaling
// are the same Eigen operations the library uses, so that the results agree bit for bit (a
// different summation order would change the last bits of p, and so of the costs).
class Mine : public policy::AllocationPolicy {
 public:
  explicit Mine(const policy::SystemLayout& layout) : layout_(layout) {
    for (const policy::PlantSlot& s : layout_.plants) {
      WCS_CHECK(s.dim == 1, "this test policy handles scalar plants only");
      weight_.push_back(std::sqrt(s.Q(0, 0)));
    }
  }
  std::string name() const override { return "mine"; }
  using AllocationPolicy::Allocate;
  void Allocate(const policy::Observation& obs, Eigen::Ref<policy::Matrix> p) const override {
    const int m = layout_.m();
    for (Eigen::Index e = 0; e < obs.episodes(); ++e)
      for (int i = 0; i < m; ++i) p(i, e) = std::abs(obs.x(layout_.plants[i].offset, e) - layout_.plants[i].x_op[0]) * weight_[i];
    for (Eigen::Index e = 0; e < obs.episodes(); ++e) {
      const double total = p.col(e).sum();
      if (total > 0.0 && std::isfinite(total)) p.col(e) *= layout_.p_max / total;
      else p.col(e).setConstant(layout_.p_max / m);
    }
  }

 private:
  policy::SystemLayout layout_;
  std::vector<double> weight_;
};

// Registers "mine" in the global registry once per process (ctest runs every test in a process
// of its own, so each test calls this).
void RegisterMine() {
  static std::once_flag once;
  std::call_once(once, [] {
    rl::PolicyRegistry::Global().Register("mine", "control-aware, re-implemented in the test",
                                          [](const rl::System& s) { return std::make_unique<Mine>(s.layout()); });
  });
}

struct MainResult {
  int exit_code = -1;
  std::string out, err;
};

// wcs::app::Main({"wcs", args...}) in this process, with std::cout and std::cerr captured.
MainResult RunMain(const std::vector<std::string>& args) {
  std::vector<std::string> storage = {"wcs"};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  MainResult r;
  r.exit_code = app::Main(static_cast<int>(storage.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

const json& PolicyEntry(const json& policies, const std::string& name) {
  for (const json& p : policies)
    if (p.at("policy") == name) return p;
  ADD_FAILURE() << "no policy " << name << " in " << policies.dump();
  static const json none;
  return none;
}

const std::string kNoisy = SourcePath("scenarios/paper-noisy.yaml");

TEST(Extension, APolicyOfOneOwnCostsExactlyWhatTheBuiltInItReimplementsCostsEpisodeByEpisode) {
  RegisterMine();
  const rl::System system = formats::BuildSystem(formats::LoadScenario(kNoisy));
  rl::SimulationOptions so;
  so.episodes = 300;
  so.seed = 11;
  so.threads = 2;
  const rl::Evaluation ev = rl::EvaluateNamedPolicies(system, nullptr, {"mine", "control-aware"}, so);
  ASSERT_EQ(ev.policies.size(), 2u);
  EXPECT_EQ(ev.policies[0].name, "mine");
  EXPECT_EQ(ev.policies[1].name, "control-aware");
  ASSERT_EQ(ev.policies[0].result.cost.size(), 300);
  for (int e = 0; e < 300; ++e) {
    ASSERT_EQ(ev.policies[0].result.cost[e], ev.policies[1].result.cost[e]) << "episode " << e;
    ASSERT_EQ(ev.policies[0].result.discounted_cost[e], ev.policies[1].result.discounted_cost[e]) << "episode " << e;
  }
  EXPECT_EQ(ev.wins[1], 0.5);
  // Not a vacuous match: the policy moves power with the states, unlike equal.
  const rl::Evaluation eq = rl::EvaluateNamedPolicies(system, nullptr, {"equal"}, so);
  EXPECT_NE(eq.policies[0].summary.mean, ev.policies[0].summary.mean);
}

TEST(Extension, SimulateOffersThePolicyByNameAndMatchesTheBuiltInOnTheSameSeed) {
  RegisterMine();
  const MainResult both = RunMain({"simulate", kNoisy, "--policy", "mine,control-aware", "--episodes", "400", "--seed", "3",
                                   "--threads", "2", "--json"});
  ASSERT_EQ(both.exit_code, 0) << both.err;
  const json j = json::parse(both.out)["policies"];
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["policy"], "mine");
  EXPECT_EQ(j[1]["policy"], "control-aware");
  for (const char* k : {"episodes", "horizon", "seed", "mean", "std_error", "median", "std_dev", "diverged"})
    EXPECT_EQ(j[0][k], j[1][k]) << k;
  EXPECT_EQ(j[0]["episodes"], 400);
  EXPECT_TRUE(std::isfinite(j[0]["mean"].get<double>()));
  EXPECT_GT(j[0]["mean"].get<double>(), 0.0);

  // Run alone, each gives the same statistics as side by side (common random numbers).
  const MainResult mine = RunMain({"simulate", kNoisy, "--policy", "mine", "--episodes", "400", "--seed", "3", "--json"});
  const MainResult ca = RunMain({"simulate", kNoisy, "--policy", "control-aware", "--episodes", "400", "--seed", "3", "--json"});
  ASSERT_EQ(mine.exit_code, 0) << mine.err;
  ASSERT_EQ(ca.exit_code, 0) << ca.err;
  const json jm = json::parse(mine.out)["policies"][0], jc = json::parse(ca.out)["policies"][0];
  EXPECT_EQ(jm["policy"], "mine");
  // Alone, each is its own reference; side by side both are paired with control-aware.
  for (const char* k : {"episodes", "horizon", "seed", "mean", "std_error", "median", "std_dev", "diverged", "mean_ci",
                        "quantile_90", "quantile_99", "mean_log_cost", "worst_1pct_share", "plants"}) {
    EXPECT_EQ(jm[k], jc[k]) << k;
    EXPECT_EQ(jc[k], j[1][k]) << k;
  }
  EXPECT_EQ(j[0]["paired"]["ratio"].get<double>(), 1.0);
}

TEST(Extension, EvaluateGivesWinRatesOfThePolicyOfOneOwn) {
  RegisterMine();
  const MainResult three = RunMain({"evaluate", kNoisy, "--policy", "mine,control-aware,equal", "--episodes", "500",
                                    "--seed", "5", "--json"});
  ASSERT_EQ(three.exit_code, 0) << three.err;
  const json j = json::parse(three.out);
  EXPECT_EQ(j["compared"], "mine");
  ASSERT_EQ(j["policies"].size(), 3u);
  const json& mine = PolicyEntry(j["policies"], "mine");
  const json& ca = PolicyEntry(j["policies"], "control-aware");
  const json& eq = PolicyEntry(j["policies"], "equal");
  // Identical costs in every episode: every one a tie.
  EXPECT_EQ(ca["win_rate_of_mine"].get<double>(), 0.5);
  EXPECT_EQ(mine["mean"], ca["mean"]);
  EXPECT_EQ(mine["ratio"].get<double>(), 1.0);

  const MainResult two = RunMain({"evaluate", kNoisy, "--policy", "control-aware,equal", "--episodes", "500", "--seed", "5",
                                  "--json"});
  ASSERT_EQ(two.exit_code, 0) << two.err;
  const json k = json::parse(two.out);
  const json& eq_alone = PolicyEntry(k["policies"], "equal");
  EXPECT_EQ(eq["win_rate_of_mine"].get<double>(), eq_alone["win_rate_of_control-aware"].get<double>());
  // The paper's ordering, so the win rate is not a tie by construction.
  EXPECT_GT(eq["win_rate_of_mine"].get<double>(), 0.5);
  EXPECT_LT(eq["win_rate_of_mine"].get<double>(), 1.0);
  EXPECT_EQ(eq["mean"], eq_alone["mean"]);
}

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  return out;
}

TEST(Extension, ASweepRunsThePolicyOfOneOwnAndItsColumnsEqualTheBuiltIns) {
  RegisterMine();
  TempDir dir;
  Write(dir / "base.yaml", R"(sample_period: 0.1
power_budget: 3
seed: 7
plants:
  - {name: a, model: scalar, alpha: 1.2}
  - {name: b, model: scalar, alpha: 0.8}
  - {name: c, model: scalar, alpha: 1.6, controller: {Q: 2.0, R: 0.1}, cost: 2.0}
observation: {state_variance: 0.2, fading_variance: 0.1}
test: {episodes: 120, horizon: 20}
)");
  Write(dir / "sweep.yaml", "base: base.yaml\nrun: baselines\npolicies: [mine, control-aware]\n"
                            "grid:\n  power_budget: [2, 5]\nseeds: 2\n");
  const std::string out = dir / "out";
  const MainResult r = RunMain({"sweep", dir / "sweep.yaml", "--out", out, "--quiet", "--no-figures", "--jobs", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;

  std::istringstream csv(ReadFile(out + "/sweep.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  const std::vector<std::string> header = SplitCsv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t c = 0; c < header.size(); ++c) col[header[c]] = c;
  const std::vector<std::string> stats = {"mean", "std_error", "median", "diverged", "ratio_to_control_aware"};
  for (const std::string& s : stats) {
    ASSERT_EQ(col.count("mine." + s), 1u) << s << " in " << line;
    ASSERT_EQ(col.count("control-aware." + s), 1u) << s << " in " << line;
  }
  int rows = 0;
  std::map<std::string, int> budgets;
  while (std::getline(csv, line)) {
    const std::vector<std::string> row = SplitCsv(line);
    ASSERT_EQ(row.size(), header.size()) << line;
    ++rows;
    ++budgets[row[col.at("power_budget")]];
    for (const std::string& s : stats) EXPECT_EQ(row[col.at("mine." + s)], row[col.at("control-aware." + s)]) << s << ": " << line;
    EXPECT_EQ(row[col.at("mine.ratio_to_control_aware")], "1");
    EXPECT_GT(std::stod(row[col.at("mine.mean")]), 0.0);
  }
  EXPECT_EQ(rows, 4);
  EXPECT_EQ(budgets, (std::map<std::string, int>{{"2", 2}, {"5", 2}}));
}

TEST(Extension, RegistryListsNamesInRegistrationOrder) {
  rl::PolicyRegistry r;
  EXPECT_TRUE(r.Names().empty());
  const auto factory = [](const rl::System& s) { return std::make_unique<Mine>(s.layout()); };
  r.Register("zeta", "z", factory);
  r.Register("alpha", "a", factory);
  r.Register("m.i_x+2-3", "m", factory);
  EXPECT_EQ(r.Names(), (std::vector<std::string>{"zeta", "alpha", "m.i_x+2-3"}));
  EXPECT_TRUE(r.Contains("alpha"));
  EXPECT_FALSE(r.Contains("beta"));
  EXPECT_EQ(r.Summary("alpha"), "a");

  RegisterMine();
  std::vector<std::string> expected = rl::BuiltinPolicyNames();
  for (const std::string& n : rl::SchedulingPolicyNames()) expected.push_back(n);  // registered after the built-ins
  expected.push_back("mine");
  EXPECT_EQ(rl::PolicyRegistry::Global().Names(), expected);
  EXPECT_EQ(rl::PolicyRegistry::Global().Summary("mine"), "control-aware, re-implemented in the test");
}

TEST(Extension, RegistryRejectsDuplicateInvalidAndReservedNames) {
  rl::PolicyRegistry r;
  const auto factory = [](const rl::System& s) { return std::make_unique<Mine>(s.layout()); };
  r.Register("mine", "", factory);
  EXPECT_THROW(r.Register("mine", "", factory), InputError);
  for (const std::string& bad : std::vector<std::string>{"", "two words", "a/b", "a,b", "x=y", "caf\xc3\xa9", std::string(65, 'a')})
    EXPECT_THROW(r.Register(bad, "", factory), InputError) << "'" << bad << "'";
  EXPECT_NO_THROW(r.Register(std::string(64, 'a'), "", factory));
  EXPECT_THROW(r.Register("learned", "", factory), InputError);
  EXPECT_THROW(r.Register("null", "", nullptr), InputError);
  EXPECT_EQ(r.Names(), (std::vector<std::string>{"mine", std::string(64, 'a')}));

  RegisterMine();
  EXPECT_THROW(rl::PolicyRegistry::Global().Register("mine", "", factory), InputError);
  EXPECT_THROW(rl::PolicyRegistry::Global().Register("control-aware", "", factory), InputError);
  EXPECT_THROW(rl::PolicyRegistry::Global().Register("learned", "", factory), InputError);
}

TEST(Extension, MakingAnUnknownPolicyNamesTheRegisteredOnes) {
  RegisterMine();
  const rl::System system = formats::BuildSystem(formats::LoadScenario(kNoisy));
  try {
    rl::MakePolicy("yours", system);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "unknown policy 'yours': expected one of equal, control-aware, myopic-optimal, round-robin, largest-x-first, max-weight, mine");
  }
  EXPECT_EQ(rl::MakePolicy("mine", system)->name(), "mine");
}

TEST(Extension, ParsePolicyListKeepsTheOrderAndRejectsDuplicatesAndUnknownNames) {
  RegisterMine();
  EXPECT_EQ(rl::ParsePolicyList("--policy", "mine, equal,control-aware"),
            (std::vector<std::string>{"mine", "equal", "control-aware"}));
  EXPECT_THROW(rl::ParsePolicyList("--policy", "mine,equal,mine"), InputError);
  EXPECT_THROW(rl::ParsePolicyList("--policy", "mine,,equal"), InputError);
  EXPECT_THROW(rl::ParsePolicyList("--policy", "mine,yours"), InputError);
  rl::PolicyRegistry empty;
  EXPECT_THROW(rl::ParsePolicyList("--policy", "mine", empty), InputError);
  try {
    rl::ParsePolicyList("--policy", "equal,mine,equal");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--policy: policy 'equal' is listed twice");
  }
}

TEST(Extension, AnUnknownPolicyOnTheCommandLineExitsTwoWithOneLine) {
  RegisterMine();
  for (const std::string& command : std::vector<std::string>{"simulate", "evaluate"}) {
    const MainResult r = RunMain({command, kNoisy, "--policy", "mine,yours", "--episodes", "10"});
    EXPECT_EQ(r.exit_code, 2) << command;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("unknown policy 'yours', expected one of equal, control-aware, myopic-optimal, round-robin, largest-x-first, max-weight, mine"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.out, "") << command;
  }
}

}  // namespace
}  // namespace wcs::testing

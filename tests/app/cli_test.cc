// The wcs executable as a user runs it: help, output formats, reproducibility across thread
// counts, one-line errors with exit status 2 and no partial output, and the baseline means of
// `wcs simulate scenarios/paper-noisy.yaml` against an independent Monte Carlo.

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/paper_monte_carlo.h"
#include "tests/support/test_support.h"

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

std::string Scenario(const std::string& name) { return "'" + SourcePath("scenarios/" + name + ".yaml") + "'"; }

TEST(Cli, HelpListsEveryCommandAndExitsZero) {
  const CommandResult r = RunWcs("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* c : {"discretise", "simulate", "train", "evaluate", "reproduce"}) EXPECT_NE(r.out.find(c), std::string::npos) << c;
  for (const char* c : {"discretise", "simulate", "train", "evaluate", "reproduce"}) {
    const CommandResult h = RunWcs(std::string(c) + " --help");
    EXPECT_EQ(h.exit_code, 0) << c;
    EXPECT_NE(h.out.find("usage: wcs " + std::string(c)), std::string::npos) << c;
  }
}

TEST(Cli, NoCommandOrAnUnknownOneExitsTwoWithOneLine) {
  EXPECT_EQ(RunWcs("").exit_code, 2);
  const CommandResult r = RunWcs("simulat scenarios/x.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err), 1);
  EXPECT_NE(r.err.find("unknown command 'simulat'"), std::string::npos);
}

TEST(Cli, SimulateJsonHasTheDocumentedFields) {
  const CommandResult r = RunWcs("simulate " + Scenario("paper-noisy") + " --policy control-aware --episodes 200 --horizon 40 --seed 7 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out)["policies"][0];
  EXPECT_EQ(j["policy"], "control-aware");
  EXPECT_EQ(j["episodes"], 200);
  EXPECT_EQ(j["horizon"], 40);
  EXPECT_EQ(j["seed"], 7);
  for (const char* k : {"mean", "std_error", "median"}) EXPECT_TRUE(j[k].is_number()) << k;
  EXPECT_GT(j["mean"].get<double>(), 0.0);
}

TEST(Cli, DiscretiseJsonMatchesTheScalarClosedForms) {
  const CommandResult r = RunWcs("discretise " + Scenario("paper-noisy") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_DOUBLE_EQ(j["sample_period"].get<double>(), 0.1);
  ASSERT_EQ(j["plants"].size(), 10u);
  for (int i = 0; i < 10; ++i) {
    const json& p = j["plants"][i];
    const double alpha = 0.5 + 1.5 * i / 9.0, Ts = 0.1;
    const double a = std::exp(alpha * Ts), b = (a - 1) / alpha;
    // Scalar DARE with q = 1, r = 0.1: positive root of b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0.
    const double q = 1, rr = 0.1, c1 = rr - a * a * rr - q * b * b;
    const double P = (-c1 + std::sqrt(c1 * c1 + 4 * b * b * q * rr)) / (2 * b * b);
    const double K = a * b * P / (rr + b * b * P);
    EXPECT_EQ(p["name"], "p" + std::to_string(i + 1));
    EXPECT_NEAR(p["Ac"][0][0].get<double>(), alpha, 1e-15);
    EXPECT_NEAR(p["A"][0][0].get<double>(), a, 1e-10 * a);
    EXPECT_NEAR(p["B"][0][0].get<double>(), b, 1e-10 * b);
    EXPECT_NEAR(p["K"][0][0].get<double>(), K, 1e-9 * K);
  }
}

// Every file of --out, byte for byte, for 1 and 2 threads: linear and nonlinear (CVODE) modes;
// report.html, which records the run's time and thread count, only exists in both.
TEST(Cli, SimulateOutputFilesAreByteIdenticalForOneAndTwoThreads) {
  for (const auto& [scenario, episodes] : {std::pair<std::string, int>{"paper-noisy", 400}, {"pendulum-nonlinear", 150}}) {
    TempDir tmp;
    for (int threads : {1, 2}) {
      const CommandResult r = RunWcs("simulate " + Scenario(scenario) + " --policy equal,control-aware,myopic-optimal --episodes " +
                                     std::to_string(episodes) + " --horizon 30 --seed 3 --threads " + std::to_string(threads) +
                                     " --no-figures --out '" + tmp / ("t" + std::to_string(threads)) + "'");
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    int files = 0;
    for (const auto& f : fs::directory_iterator(tmp / "t1")) {
      const std::string name = f.path().filename().string();
      const std::string a = ReadFile(f.path().string()), b = ReadFile(tmp / ("t2/" + name));
      EXPECT_FALSE(a.empty()) << name;
      ++files;
      if (name == "report.html") continue;
      EXPECT_TRUE(a == b) << scenario << ": " << name << " differs between 1 and 2 threads";
    }
    EXPECT_EQ(files, 12) << "scenario.yaml, costs.csv, summary.json, one trajectory per policy, trajectories.csv, four figure data files "
                            "(costs, paired, plants, trajectory of episode 0), report.html";
  }
}

TEST(Cli, SimulateTrajectoriesRefusesABadEntryNamingTheFlagAndWritesNothing) {
  TempDir tmp;
  const CommandResult r = RunWcs("simulate " + Scenario("paper-noisy") + " --episodes 50 --trajectories 3,fifty --out '" + tmp / "o" + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--trajectories: expected an episode index 0..49, best or worst, got 'fifty' in '3,fifty'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "o"));
  const CommandResult ok = RunWcs("simulate " + Scenario("paper-noisy") + " --episodes 50 --horizon 10 --trajectories 3,7 --no-figures --out '" +
                                  tmp / "p" + "'");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(tmp / "p/trajectory-control-aware-episode-3.csv"));
  EXPECT_TRUE(fs::exists(tmp / "p/trajectory-control-aware-episode-7.csv"));
  EXPECT_FALSE(fs::exists(tmp / "p/trajectory-control-aware.csv"));  // episode 0 was not chosen
  EXPECT_EQ(Lines(ReadFile(tmp / "p/trajectories.csv")), 3);
}

// train: byte-identical train.csv and policy.json for 1 and 2 threads; evaluate reads the policy
// back and compares all four policies on common random numbers.
// paper-noisy's per-plant network pre-trains 2000 minibatches of 1024 plant samples; 100 are
// enough for what these tests check (and keep them short under the sanitizers).
const std::string kShortPretraining = " --set learner.pretrain_iterations=100";

TEST(Cli, TrainIsByteIdenticalForOneAndTwoThreadsAndEvaluateReadsItsPolicy) {
  TempDir tmp;
  for (int threads : {1, 2}) {
    const CommandResult r = RunWcs("train " + Scenario("paper-noisy") + kShortPretraining + " --iterations 4 --episodes 120 --horizon 10 --seed 9 --quiet --threads " +
                                   std::to_string(threads) + " --out '" + tmp / ("t" + std::to_string(threads)) + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (const char* f : {"train.csv", "policy.json", "scenario.yaml", "train-summary.json"}) {
    const std::string a = ReadFile(tmp / ("t1/" + std::string(f)));
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == ReadFile(tmp / ("t2/" + std::string(f)))) << f << " differs between 1 and 2 threads";
  }
  EXPECT_EQ(Lines(ReadFile(tmp / "t1/train.csv")), 5);  // header + 4 iterations
  // The learning curve's data (one row per iteration), the evaluated policies and the report.
  EXPECT_EQ(Lines(ReadFile(tmp / "t1/fig-training.csv")), 5);
  const std::string baselines = ReadFile(tmp / "t1/fig-baselines.csv");
  EXPECT_EQ(Lines(baselines), 5);
  EXPECT_EQ(baselines.rfind("policy,mean,lower,upper,episodes,diverged\nlearned,", 0), 0u) << baselines;
  const std::string report = ReadFile(tmp / "t1/report.html");
  for (const char* s : {"id=\"run\"", "id=\"statistics\"", "id=\"scenario\"", "myopic-optimal", "--iterations 4"})
    EXPECT_NE(report.find(s), std::string::npos) << s;
  const CommandResult ev = RunWcs("evaluate " + Scenario("paper-noisy") + " --policy-file '" + tmp / "t1/policy.json" +
                                  "' --episodes 200 --seed 4 --json --out '" + tmp / "ev" + "'");
  ASSERT_EQ(ev.exit_code, 0) << ev.err;
  const json j = json::parse(ev.out);
  ASSERT_EQ(j["policies"].size(), 4u);
  EXPECT_EQ(j["policies"][0]["policy"], "learned");
  EXPECT_EQ(j["policies"][3]["policy"], "myopic-optimal");
  EXPECT_EQ(Lines(ReadFile(tmp / "ev/eval.csv")), 1 + 4 * 200);
  // Episode 0's trajectory of every policy, the trained one too (the default --trajectories 0).
  EXPECT_EQ(Lines(ReadFile(tmp / "ev/trajectory-learned.csv")), 1 + 41);
  EXPECT_EQ(Lines(ReadFile(tmp / "ev/trajectories.csv")), 2);
  // The resolved scenario written by train loads again as a scenario (with its learner section).
  EXPECT_EQ(RunWcs("simulate '" + tmp / "t1/scenario.yaml" + "' --episodes 10 --json").exit_code, 0);
}

TEST(Cli, EvaluateRejectsTruncatedPolicyFilesAndPoliciesOfOtherScenarios) {
  TempDir tmp;
  ASSERT_EQ(RunWcs("train " + Scenario("paper-noisy") + kShortPretraining + " --iterations 1 --episodes 40 --horizon 5 --quiet --out '" + tmp / "t" + "'").exit_code, 0);
  const std::string policy = ReadFile(tmp / "t/policy.json");
  {
    std::FILE* f = std::fopen((tmp / "truncated.json").c_str(), "w");
    std::fwrite(policy.data(), 1, policy.size() / 2, f);
    std::fclose(f);
  }
  const CommandResult r1 = RunWcs("evaluate " + Scenario("paper-noisy") + " --policy-file '" + tmp / "truncated.json" + "'");
  EXPECT_EQ(r1.exit_code, 2);
  EXPECT_EQ(Lines(r1.err), 1) << r1.err;
  EXPECT_NE(r1.err.find("truncated.json"), std::string::npos) << r1.err;
  // paper-clean has 15 plants: the 10-plant policy does not fit, whatever the hash says.
  const CommandResult r2 = RunWcs("evaluate " + Scenario("paper-clean") + " --policy-file '" + tmp / "t/policy.json" + "'");
  EXPECT_EQ(r2.exit_code, 2);
  EXPECT_NE(r2.err.find("scenario_hash"), std::string::npos) << r2.err;
  const CommandResult r3 = RunWcs("evaluate " + Scenario("paper-clean") + " --policy-file '" + tmp / "t/policy.json" + "' --allow-other-scenario");
  EXPECT_EQ(r3.exit_code, 2);
  EXPECT_NE(r3.err.find("plants"), std::string::npos) << r3.err;
}

TEST(Cli, BadLearnerSectionsNameFileLineAndKey) {
  TempDir tmp;
  std::string base = ReadFile(SourcePath("scenarios/paper-noisy.yaml"));
  if (const auto at = base.find("\nlearner:"); at != std::string::npos) base.resize(at + 1);
  const std::pair<const char*, const char*> cases[] = {
      {"learner:\n  iterationz: 3\n", "learner.iterationz: unknown key"},
      {"learner:\n  exploration_std: [0.5, -1]\n", "std"},
      {"learner:\n  policy: {architecture: tree}\n", "learner.policy.architecture: expected one of central, per-plant"},
      {"learner:\n  policy: {precision: half}\n", "learner.policy.precision: expected one of float32, float64"},
      {"learner:\n  horizon: forever\n", "learner.horizon"},
      {"learner:\n  constraint: {average_power: 1.2, dual_step: 0.5}\n",
       "learner.constraint.average_power: expected >= power_budget 3 unless learner.policy.unused_power_logit is true"},
      {"learner:\n  constraint: {average_power: 1.2}\n", "learner.constraint: expected {average_power: P_avg, dual_step: eta}, got no dual_step"},
      {"learner:\n  constraint: {average_power: -1, dual_step: 0.5}\n", "learner.constraint.average_power: expected a number > 0, got -1"},
      {"learner:\n  constraint: {average_power: 1, dual_step: 0}\n", "learner.constraint.dual_step: expected a number > 0, got 0"},
      {"learner:\n  constraint: {average_power: 1, dual_stp: 1}\n", "learner.constraint.dual_stp: unknown key"}};
  int k = 0;
  for (const auto& [section, expected] : cases) {
    const std::string path = tmp / ("s" + std::to_string(k++) + ".yaml");
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs((base + section).c_str(), f);
    std::fclose(f);
    const CommandResult r = RunWcs("train '" + path + "' --iterations 1 --out '" + tmp / "out" + "'");
    EXPECT_EQ(r.exit_code, 2) << section;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(path + ":"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
}

struct BadCall {
  const char* args;
  const char* must_contain;
};

// Names the parameter by its command line in test output (and in ctest's test names).
void PrintTo(const BadCall& c, std::ostream* os) { *os << c.args; }

class CliBadInput : public ::testing::TestWithParam<BadCall> {};

TEST_P(CliBadInput, ExitsTwoWithOneLineAndWritesNothing) {
  TempDir tmp;
  std::string args = GetParam().args;
  const std::string scenario = SourcePath("scenarios/paper-noisy.yaml");
  const std::string bad = TestDataPath("bad/non_square_ac.yaml");
  for (auto [key, value] : {std::pair<std::string, std::string>{"SCEN", scenario}, {"BAD", bad}})
    for (std::size_t pos; (pos = args.find(key)) != std::string::npos;) args.replace(pos, key.size(), "'" + value + "'");
  const std::string out = tmp / "out";
  const CommandResult r = RunWcs(args + " --out '" + out + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(GetParam().must_contain), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "no output may be left behind";
}

INSTANTIATE_TEST_SUITE_P(
    Flags, CliBadInput,
    ::testing::Values(BadCall{"simulate SCEN --episodes 0", "--episodes"}, BadCall{"simulate SCEN --horizon -3", "--horizon"},
                      BadCall{"simulate SCEN --threads 0", "--threads"}, BadCall{"simulate SCEN --policy greedy", "greedy"},
                      BadCall{"simulate SCEN --episodes ten", "episodes"}, BadCall{"simulate SCEN --frobnicate", "frobnicate"},
                      BadCall{"simulate SCEN --seed -1", "--seed"}, BadCall{"simulate /nonexistent.yaml", "/nonexistent.yaml"},
                      BadCall{"simulate BAD", "non_square_ac.yaml:"}, BadCall{"train SCEN --iterations -1", "--iterations"},
                      BadCall{"train BAD", "non_square_ac.yaml:"}, BadCall{"evaluate SCEN --policy-file /nonexistent.json", "/nonexistent.json"},
                      BadCall{"reproduce paper-dirty", "paper-dirty"}));

TEST(Cli, OutputThatIsAFileIsRejectedBeforeAnyWork) {
  TempDir tmp;
  const std::string file = tmp / "plain-file";
  { std::FILE* f = std::fopen(file.c_str(), "w"); std::fputs("keep me\n", f); std::fclose(f); }
  const CommandResult r = RunWcs("simulate " + Scenario("paper-noisy") + " --episodes 10 --out '" + file + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not a directory"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(file), "keep me\n");
}

// The must-show of the core issue: the command-line means on the scenario file agree with an
// independent implementation of the same definition within 3 combined standard errors (mean
// cost, and mean log cost, which has light tails; see tests/rl/simulate_test.cc).
TEST(Cli, PaperNoisyBaselineMeansAgreeWithAnIndependentMonteCarlo) {
  constexpr int kEpisodes = 10000, kT = 40;
  TempDir tmp;
  const CommandResult r = RunWcs("simulate " + Scenario("paper-noisy") + " --policy equal,control-aware --episodes " +
                                 std::to_string(kEpisodes) + " --horizon 40 --seed 11 --threads 2 --out '" + tmp / "run" + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Per-episode costs from costs.csv: episode, equal.cost, equal.discounted_cost, equal.diverged, control-aware...
  std::vector<double> eq, ca;
  std::istringstream in(ReadFile(tmp / "run/costs.csv"));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::istringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 7u);
    eq.push_back(v[1]);
    ca.push_back(v[4]);
  }
  ASSERT_EQ(eq.size(), static_cast<std::size_t>(kEpisodes));
  for (auto [baseline, costs] : {std::pair{Baseline::kEqual, eq}, std::pair{Baseline::kControlAware, ca}}) {
    const McEstimate got = Estimate(costs);
    const McEstimate ref = IndependentMonteCarlo(baseline, kEpisodes, kT, 99);
    EXPECT_NEAR(got.mean, ref.mean, 3.0 * std::hypot(got.se, ref.se));
    EXPECT_NEAR(got.log_mean, ref.log_mean, 3.0 * std::hypot(got.log_se, ref.log_se));
    std::printf("[ measure  ] %s: wcs simulate %.1f (SE %.1f), independent %.1f (SE %.1f): %.2f combined SE\n",
                baseline == Baseline::kEqual ? "equal" : "control-aware", got.mean, got.se, ref.mean, ref.se,
                (got.mean - ref.mean) / std::hypot(got.se, ref.se));
  }
}

}  // namespace
}  // namespace wcs::testing

// wcs reproduce as a library call: where scenarios are found, and a tiny end-to-end run that
// writes every file the command documents, with summary.json recording seeds and the evaluation.

#include "wcs/studies/reproduce.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/scenario_file.h"

namespace wcs::studies {
namespace {

namespace fs = std::filesystem;

TEST(FindScenario, LooksInTheWorkingDirectoryThenTheInstalledThenTheSourceTreeScenarios) {
  const std::vector<std::string> dirs = ScenarioSearchPath();
  ASSERT_GE(dirs.size(), 2u);
  EXPECT_EQ(dirs.front(), "scenarios");
  EXPECT_EQ(fs::weakly_canonical(dirs.back()), fs::weakly_canonical(wcs::testing::SourcePath("scenarios")));
  if (dirs.size() == 3) {
    EXPECT_NE(dirs[1].find("/../share/wcs/scenarios"), std::string::npos) << dirs[1];
  }
  const std::string found = FindScenario("paper-noisy");
  EXPECT_TRUE(fs::exists(found)) << found;
  EXPECT_EQ(fs::path(found).filename(), "paper-noisy.yaml");
}

TEST(FindScenario, NamesTheMissingFile) {
  try {
    FindScenario("paper-dirty");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scenarios/paper-dirty.yaml"), std::string::npos) << e.what();
  }
}

TEST(ResolveReproduceTarget, TakesAFileAsItIsAndANameFromTheScenarioFolders) {
  const ReproduceTarget named = ResolveReproduceTarget("paper-noisy");
  EXPECT_EQ(named.name, "paper-noisy");
  EXPECT_EQ(fs::weakly_canonical(named.path), fs::weakly_canonical(FindScenario("paper-noisy")));
  const std::string file = wcs::testing::SourcePath("scenarios/heterogeneous-mix.yaml");
  const ReproduceTarget given = ResolveReproduceTarget(file);
  EXPECT_EQ(given.path, file);
  EXPECT_EQ(given.name, "heterogeneous-mix");
  // A path that does not exist is still a file (its error names it when loaded), not a name.
  EXPECT_EQ(ResolveReproduceTarget("mine/missing.yml").name, "missing");
  EXPECT_THROW(ResolveReproduceTarget("no-such-scenario"), InputError);
}

TEST(ReproduceCommand, RunsAnyScenarioFileEndToEndIntoAStagedLockedFolderWithAReport) {
  wcs::testing::TempDir tmp;
  // heterogeneous-mix (linear, nonlinear and expression plants) with a short pre-training.
  const std::string scenario = tmp / "mix.yaml";
  {
    std::string text = wcs::testing::ReadFile(wcs::testing::SourcePath("scenarios/heterogeneous-mix.yaml"));
    if (const auto at = text.find("\nlearner:"); at != std::string::npos) text.resize(at + 1);
    std::ofstream(scenario) << text << "\nlearner: {pretrain_iterations: 10, episodes: 8}\n";
  }
  const std::string out = tmp / "run";
  const auto r = wcs::testing::RunWcs("reproduce '" + scenario + "' --iterations 2 --test-episodes 20 --threads 2 --out '" + out + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("iteration"), std::string::npos) << "no progress into a file: " << r.err;
  EXPECT_NE(r.out.find("test: 20 episodes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("paired /control-aware"), std::string::npos) << r.out;
  for (const char* f : {"policy.json", "eval.csv", "summary.json", "report.html", "trajectory-learned.csv", "trajectory-equal.csv",
                        "slice.csv", "training-curve.csv"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  const nlohmann::json s = nlohmann::json::parse(wcs::testing::ReadFile(out + "/summary.json"));
  EXPECT_EQ(s["scenario_file"], scenario);
  EXPECT_EQ(s["evaluation"]["episodes"], 20);
  const std::string report = wcs::testing::ReadFile(out + "/report.html");
  EXPECT_NE(report.find("<td>training</td><td>2 iterations x 8 episodes"), std::string::npos);
  // Nothing but the folder and its lock beside it: the staging folder was renamed into place.
  std::vector<std::string> beside;
  for (const auto& e : fs::directory_iterator(tmp.path())) beside.push_back(e.path().filename().string());
  std::sort(beside.begin(), beside.end());
  EXPECT_EQ(beside, (std::vector<std::string>{".run.lock", "mix.yaml", "run"}));
  // A second run into it is refused without --force, and the first result is kept.
  const std::string policy = wcs::testing::ReadFile(out + "/policy.json");
  const auto again = wcs::testing::RunWcs("reproduce '" + scenario + "' --iterations 1 --test-episodes 5 --out '" + out + "'");
  EXPECT_EQ(again.exit_code, 2) << again.err;
  EXPECT_EQ(wcs::testing::ReadFile(out + "/policy.json"), policy);
}

TEST(Reproduce, WritesEveryFileAndReportsTheEvaluation) {
  const fs::path dir = fs::temp_directory_path() / ("wcs-reproduce-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ReproduceOptions o;
  o.experiment = "paper-clean";
  o.out_dir = dir.string();
  o.test_episodes = 6;
  o.job.scenario = formats::LoadScenario(wcs::testing::SourcePath("scenarios/paper-clean.yaml"));
  o.job.learner = rl::TunedLearner();
  o.job.learner.train.iterations = 2;
  o.job.learner.train.episodes = 4;
  o.job.learner.train.seed = 3;
  o.figures = false;
  std::vector<std::string> lines;
  const ReproduceResult r = Reproduce(o, [&](const std::string& line) { lines.push_back(line); });
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines.front(), "reproduce paper-clean: training (2 iterations)...");
  EXPECT_EQ(lines.back(), "reproduce paper-clean: evaluating on 6 test episodes...");
  ASSERT_EQ(r.evaluation.policies.size(), 4u);
  EXPECT_EQ(r.evaluation.policies[0].name, "learned");
  for (const char* f : {"train.csv", "policy.json", "train-summary.json", "eval.csv", "summary.json", "training-curve.csv",
                        "eval-wide.csv", "slice.csv", "trajectory-learned.csv", "trajectory-control-aware.csv", "report.html",
                        "fig-costs.csv", "fig-paired.csv"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  // The trajectory format of every command (formats::TrajectoryCsv): episode 0 of the test set.
  const std::string trajectory = wcs::testing::ReadFile((dir / "trajectory-learned.csv").string());
  EXPECT_EQ(trajectory.rfind("episode,step,time,p1.x0,p1.x_obs0,p1.h,p1.h_obs,p1.p,p1.success,p1.u0,p2.x0,", 0), 0u);
  EXPECT_EQ(std::count(trajectory.begin(), trajectory.end(), '\n'), 1 + o.job.scenario.spec.test_horizon + 1);
  const nlohmann::json s = nlohmann::json::parse(wcs::testing::ReadFile((dir / "summary.json").string()));
  EXPECT_EQ(s["command"], "reproduce");
  EXPECT_EQ(s["experiment"], "paper-clean");
  EXPECT_EQ(s["training_seed"], 3);
  EXPECT_EQ(s["evaluation_seed"], o.job.scenario.spec.seed);
  EXPECT_EQ(s["evaluation"]["episodes"], 6);
  EXPECT_EQ(s["evaluation"]["policies"].size(), 4u);
  // The paired statistics against control-aware, as simulate and evaluate report them.
  EXPECT_EQ(s["evaluation"]["interval"]["reference"], "control-aware");
  EXPECT_TRUE(s["evaluation"]["policies"][0]["paired"].contains("ratio_ci"));
  // eval-wide.csv: a header and one row per test episode; slice.csv: 61 blocks of 61 rows.
  const std::string wide = wcs::testing::ReadFile((dir / "eval-wide.csv").string());
  EXPECT_EQ(wide.substr(0, wide.find('\n')), "episode,learned,equal,control-aware,myopic-optimal");
  EXPECT_EQ(std::count(wide.begin(), wide.end(), '\n'), 7);
  const std::string slice = wcs::testing::ReadFile((dir / "slice.csv").string());
  EXPECT_EQ(std::count(slice.begin(), slice.end(), '\n'), 1 + 61 * 62);
  const std::string report = ReproduceReport(o, r);
  EXPECT_EQ(report.rfind("paper-clean: trained 2 iterations x 4 episodes", 0), 0u) << report;
  EXPECT_NE(report.find("results and figures in " + dir.string()), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wcs::studies

// wcs reproduce as a library call: where scenarios are found, and a tiny end-to-end run that
// writes every file the command documents, with summary.json recording seeds and the evaluation.

#include "wcs/studies/reproduce.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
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
  if (dirs.size() == 3) EXPECT_NE(dirs[1].find("/../share/wcs/scenarios"), std::string::npos) << dirs[1];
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
  std::vector<std::string> lines;
  const ReproduceResult r = Reproduce(o, [&](const std::string& line) { lines.push_back(line); });
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines.front(), "reproduce paper-clean: training (2 iterations)...");
  EXPECT_EQ(lines.back(), "reproduce paper-clean: evaluating on 6 test episodes...");
  ASSERT_EQ(r.evaluation.policies.size(), 4u);
  EXPECT_EQ(r.evaluation.policies[0].name, "learned");
  for (const char* f : {"train.csv", "policy.json", "train-summary.json", "eval.csv", "summary.json", "training-curve.csv",
                        "eval-wide.csv", "slice.csv", "trajectory-learned.csv", "trajectory-control-aware.csv"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const nlohmann::json s = nlohmann::json::parse(wcs::testing::ReadFile((dir / "summary.json").string()));
  EXPECT_EQ(s["command"], "reproduce");
  EXPECT_EQ(s["experiment"], "paper-clean");
  EXPECT_EQ(s["training_seed"], 3);
  EXPECT_EQ(s["evaluation_seed"], o.job.scenario.spec.seed);
  EXPECT_EQ(s["evaluation"]["episodes"], 6);
  EXPECT_EQ(s["evaluation"]["policies"].size(), 4u);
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

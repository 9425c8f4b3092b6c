// Scenario composition: `base:` files merged under the including file and `--set` overrides give
// the same spec as the equivalent scenario written out by hand, and every case of the corpus
// tests/data/bad/compose fails with one line that names where the bad value was written: the base
// file and its line, or the --set.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/presets.h"

namespace wcs::formats {
namespace {

using wcs::testing::ReadFile;
using wcs::testing::RunWcs;
using wcs::testing::SourcePath;
using wcs::testing::TempDir;
using wcs::testing::TestDataPath;

template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

// The reference: a scenario written out by hand. Two specs are the same scenario when their
// resolved YAML (every value, every default) is the same text.
std::string Resolved(const LoadedScenario& sc) { return ResolvedScenarioYaml(sc.spec); }

const char* kBase = R"(sample_period: 0.1
power_budget: 3
seed: 7
observation:
  state_variance: 0.5
  fading_variance: 0.1
plant_defaults:
  controller: {Q: 1, R: 0.1}
plants:
  - name: a
    model: scalar
    alpha: 1.2
  - name: b
    model: scalar
    alpha: 0.8
test: {episodes: 100, horizon: 20}
)";

TEST(ScenarioCompose, BaseMergesMapsDeeplyAndReplacesScalarsAndLists) {
  TempDir dir;
  Write(dir / "base.yaml", kBase);
  Write(dir / "child.yaml", R"(base: base.yaml
power_budget: 5
observation:
  fading_variance: 0.2
test: {episodes: 50}
plants:
  - name: only
    model: scalar
    alpha: 2
)");
  // By hand: what the merge rules say the child means.
  const LoadedScenario expected = ParseScenario(R"(sample_period: 0.1
power_budget: 5
seed: 7
observation:
  state_variance: 0.5
  fading_variance: 0.2
plant_defaults:
  controller: {Q: 1, R: 0.1}
plants:
  - name: only
    model: scalar
    alpha: 2
test: {episodes: 50, horizon: 20}
)", "expected.yaml");
  const LoadedScenario child = LoadScenario(dir / "child.yaml");
  EXPECT_EQ(Resolved(child), Resolved(expected));
  EXPECT_EQ(child.plant_where.at("only"), dir / "child.yaml" + ":7");
  EXPECT_EQ(child.plant_line.at("only"), 7);
}

TEST(ScenarioCompose, BasesChainAndPlantsKeepTheirBaseFileLines) {
  TempDir dir;
  std::filesystem::create_directory(dir / "sub");
  Write(dir / "sub/base.yaml", kBase);
  Write(dir / "middle.yaml", "base: sub/base.yaml\npower_budget: 4\n");
  Write(dir / "top.yaml", "# a comment\nbase: middle.yaml\nseed: 9\n");
  const LoadedScenario top = LoadScenario(dir / "top.yaml");
  std::string text = kBase;
  text = std::regex_replace(text, std::regex("power_budget: 3"), "power_budget: 4");
  text = std::regex_replace(text, std::regex("seed: 7"), "seed: 9");
  EXPECT_EQ(Resolved(top), Resolved(ParseScenario(text, "by-hand.yaml")));
  EXPECT_EQ(top.plant_where.at("a"), dir / "sub/base.yaml" + ":10");
  EXPECT_EQ(top.plant_where.at("b"), dir / "sub/base.yaml" + ":13");
}

TEST(ScenarioCompose, SetEqualsEditingTheFile) {
  TempDir dir;
  Write(dir / "base.yaml", kBase);
  const LoadedScenario set =
      LoadScenario(dir / "base.yaml", {"plants[1].alpha=1.5", "observation.state_variance=0.1", "power_budget=8",
                                       "plant_defaults.fading_rate=2", "integrator={method: adams}"});
  std::string text = kBase;
  text = std::regex_replace(text, std::regex("alpha: 0.8"), "alpha: 1.5");
  text = std::regex_replace(text, std::regex("state_variance: 0.5"), "state_variance: 0.1");
  text = std::regex_replace(text, std::regex("power_budget: 3"), "power_budget: 8");
  text = std::regex_replace(text, std::regex("controller: \\{Q: 1, R: 0.1\\}"), "controller: {Q: 1, R: 0.1}\n  fading_rate: 2");
  text += "integrator: {method: adams}\n";
  EXPECT_EQ(Resolved(set), Resolved(ParseScenario(text, "by-hand.yaml")));
  EXPECT_EQ(set.spec.p_max, 8.0);
  EXPECT_EQ(set.spec.plants[1].fading_rate, 2.0);
}

TEST(ScenarioCompose, DottedIndexIsTheSameAsBrackets) {
  TempDir dir;
  Write(dir / "base.yaml", kBase);
  EXPECT_EQ(Resolved(LoadScenario(dir / "base.yaml", {"plants.1.alpha=1.5"})),
            Resolved(LoadScenario(dir / "base.yaml", {"plants[1].alpha=1.5"})));
}

TEST(ScenarioCompose, LaterOverridesWinAndAMapValueReplacesTheWholeMap) {
  TempDir dir;
  Write(dir / "base.yaml", kBase);
  const LoadedScenario sc = LoadScenario(dir / "base.yaml", {"power_budget=4", "power_budget=6"});
  EXPECT_EQ(sc.spec.p_max, 6.0);
  // observation={...} replaces the map: fading_variance falls back to its default (0).
  const LoadedScenario m = LoadScenario(dir / "base.yaml", {"observation={state_variance: 0.25}"});
  EXPECT_EQ(m.spec.observation_state_variance, 0.25);
  EXPECT_EQ(m.spec.observation_fading_variance, 0.0);
}

TEST(ScenarioCompose, LearnerSectionIsComposedToo) {
  TempDir dir;
  Write(dir / "base.yaml", std::string(kBase) + "learner:\n  iterations: 30\n  policy: {hidden: [8]}\n");
  Write(dir / "child.yaml", "base: base.yaml\nlearner:\n  episodes: 12\n");
  const LoadedScenario sc = LoadScenario(dir / "child.yaml", {"learner.policy.hidden=[4, 4]"});
  const rl::LearnerSpec l = ParseLearner(sc, rl::TunedLearner());
  EXPECT_EQ(l.train.iterations, 30);
  EXPECT_EQ(l.train.episodes, 12);
  EXPECT_EQ(l.policy.hidden, (std::vector<int>{4, 4}));
  const std::string msg = ErrorOf([&] {
    ParseLearner(LoadScenario(dir / "child.yaml", {"learner.iterations=many"}), rl::TunedLearner());
  });
  EXPECT_EQ(msg.rfind("--set learner.iterations=many: learner.iterations: expected an integer", 0), 0u) << msg;
  const std::string from_base = ErrorOf([&] {
    Write(dir / "base2.yaml", std::string(kBase) + "learner:\n  iterations: many\n");
    Write(dir / "child2.yaml", "base: base2.yaml\n");
    ParseLearner(LoadScenario(dir / "child2.yaml"), rl::TunedLearner());
  });
  EXPECT_EQ(from_base.rfind(dir / "base2.yaml" + ":18: learner.iterations", 0), 0u) << from_base;
}

// Each case of tests/data/bad/compose (files starting "# expect:") is loaded with its "# set:"
// overrides; the message must be one line starting with its "# where:" (a file of the corpus and
// line, or a --set) and containing the expected text. Files without "# expect:" are bases.
TEST(ScenarioCompose, BadCompositionCorpus) {
  namespace fs = std::filesystem;
  const std::string dir = TestDataPath("bad/compose");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  int cases = 0;
  for (const std::string& f : files) {
    std::istringstream lines(ReadFile(f));
    std::string line, expect, where;
    std::vector<std::string> sets;
    while (std::getline(lines, line) && line.rfind("# ", 0) == 0) {
      if (line.rfind("# expect: ", 0) == 0) expect = line.substr(10);
      if (line.rfind("# where: ", 0) == 0) where = line.substr(9);
      if (line.rfind("# set: ", 0) == 0) sets.push_back(line.substr(7));
    }
    if (expect.empty()) continue;
    ++cases;
    SCOPED_TRACE(f);
    ASSERT_FALSE(where.empty()) << "a case needs '# where: ...'";
    const std::string msg = ErrorOf([&] { BuildSystem(LoadScenario(f, sets)); });
    ASSERT_FALSE(msg.empty()) << "no error";
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    const std::string head = where.rfind("--set ", 0) == 0 ? where + ": " : dir + "/" + where + ": ";
    const std::string head_no_line = dir + "/" + where + ":";
    EXPECT_TRUE(msg.rfind(head, 0) == 0 || msg.rfind(head_no_line, 0) == 0) << "expected it to start with " << head << "\n" << msg;
    EXPECT_NE(msg.find(expect), std::string::npos) << "expected '" << expect << "' in: " << msg;
  }
  EXPECT_GE(cases, 20);
}

TEST(ScenarioCompose, CheckPrintsTheResolvedScenarioThatLoadsBackTheSame) {
  TempDir dir;
  Write(dir / "base.yaml", kBase);
  Write(dir / "child.yaml", "base: base.yaml\npower_budget: 5\n");
  const auto r = RunWcs("scenario check '" + dir / "child.yaml" + "' --set plants[0].alpha=2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const LoadedScenario direct = LoadScenario(dir / "child.yaml", {"plants[0].alpha=2"});
  EXPECT_EQ(Resolved(ParseScenario(r.out, "printed.yaml")), Resolved(direct));
  EXPECT_NE(r.out.find("power_budget: 5"), std::string::npos);

  const auto bad = RunWcs("scenario check '" + dir / "child.yaml" + "' --set plants[0].beta=0 --set plants[0].alpha=1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err.rfind("wcs scenario: error: --set plants[0].alpha=1: plants[0]: plant 'a': ", 0), 0u) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1);
}

TEST(ScenarioCompose, SetWorksOnEveryCommand) {
  TempDir dir;
  Write(dir / "base.yaml", kBase);
  std::string edited = std::regex_replace(std::string(kBase), std::regex("power_budget: 3"), "power_budget: 6");
  Write(dir / "edited.yaml", edited);
  const std::string base = "'" + dir / "base.yaml" + "'", file = "'" + dir / "edited.yaml" + "'";
  // simulate: the same numbers as the edited file.
  const auto a = RunWcs("simulate " + base + " --set power_budget=6 --episodes 20 --json");
  const auto b = RunWcs("simulate " + file + " --episodes 20 --json");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  // discretise, train, evaluate, reproduce take it (a bad value is reported as from --set).
  for (const std::string& cmd : {"discretise " + base, "train " + base + " --out '" + dir / "t" + "'",
                                "evaluate " + base + " --policy-file x.json", "reproduce paper-noisy --out '" + dir / "r" + "'"}) {
    const auto r = RunWcs(cmd + " --set power_budget=-1");
    EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.err;
    EXPECT_NE(r.err.find("--set power_budget=-1: power_budget: expected a number > 0"), std::string::npos) << cmd << "\n" << r.err;
  }
}

}  // namespace
}  // namespace wcs::formats

// The documentation's scenario examples load (docs/scenario-format.md, docs/expression-plants.md),
// and scenario-file errors: every message is one line "FILE:LINE: KEY.PATH: what was expected, what
// was found", for the documented examples, hand-written cases and every file of the bad-input
// corpus (tests/data/bad), whose first line says what the message must contain.

#include "wcs/formats/scenario_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/plants/plant.h"

namespace wcs::formats {
namespace {

using wcs::testing::ReadFile;
using wcs::testing::SourcePath;
using wcs::testing::TestDataPath;
using wcs::testing::YamlBlocks;

// The message of the InputError that `f` throws ("" if it throws none).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string ParseError(const std::string& text) {
  return ErrorOf([&] { ParseScenario(text, "x.yaml"); });
}

TEST(ScenarioIo, DocumentationExpressionPlantExampleIsTheBuiltInPendulum) {
  const std::string doc = ReadFile(SourcePath("docs/scenario-format.md"));
  const std::vector<std::string> blocks = YamlBlocks(doc);
  const auto it = std::find_if(blocks.begin(), blocks.end(),
                               [](const std::string& b) { return b.find("model: expression") != std::string::npos; });
  ASSERT_NE(it, blocks.end());
  const LoadedScenario sc = ParseScenario(*it, "expression.yaml");
  ASSERT_EQ(sc.spec.plants.size(), 1u);
  const plants::PendulumPlant ref(plants::PendulumParams{});
  const plants::Plant& p = *sc.spec.plants[0].plant;
  EXPECT_TRUE(p.has_jacobian());
  const Eigen::Vector2d x(0.4, -1.1);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.3);
  EXPECT_LT((p.Evaluate(x, u) - ref.Evaluate(x, u)).norm(), 1e-14);
  EXPECT_EQ(BuildSystem(sc).m(), 1);
}

TEST(ScenarioIo, DocumentationErrorExamplesAreRealMessages) {
  const std::string doc = ReadFile(SourcePath("docs/scenario-format.md"));
  std::istringstream lines(doc);
  std::string line;
  int checked = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("tests/data/bad/", 0) != 0) continue;
    const std::string file = line.substr(0, line.find(':'));
    SCOPED_TRACE(file);
    const std::string msg = ErrorOf([&] {
      const LoadedScenario sc = ParseScenario(ReadFile(SourcePath(file)), file);
      BuildSystem(sc);
    });
    EXPECT_EQ(msg, line);
    ++checked;
  }
  EXPECT_GE(checked, 7);  // two general ones, five of expression plants
}

// ---------------------------------------------------------------------------------------------
// Errors

TEST(ScenarioIo, ErrorMessagesNameFileLineAndKey) {
  EXPECT_EQ(ParseError("name: x\nsample_period: 0.1\npower_budget: 1\ndynamics: nonlin\n"
                       "plants: [{name: a, model: scalar, alpha: 1}]\n"),
            "x.yaml:4: dynamics: expected one of linear, nonlinear, linearised, got 'nonlin'");
  EXPECT_EQ(ParseError("sample_period: 0.1\npower_budget: 1\nplants:\n  - name: a\n    model: linear\n"
                       "    Ac: [[1, 2, 3], [4, 5, 6]]\n    Bc: [[1], [1]]\n"),
            "x.yaml:6: plants[0].Ac: expected a square matrix, got 2x3");
  EXPECT_EQ(ParseError("sample_period: 0.1\nplants: [{name: a, model: scalar, alpha: 1}]\n"),
            "x.yaml:1: power_budget: missing required key 'power_budget' (p_max, the power budget per "
            "sample instant)");
  EXPECT_EQ(ParseError("sample_period: 0.1\npower_budget: 1\nplants:\n  - {name: a, model: scalar, alpha: 1}\n"
                       "  - {name: a, model: scalar, alpha: 2}\n"),
            "x.yaml:5: plants[1].name: expected a unique plant name, got 'a' again (first used by "
            "plants[0] at line 4)");
}

TEST(ScenarioIo, ErrorsInGeneratedPlantsNameTheGenerateEntry) {
  const std::string msg = ParseError(R"(sample_period: 0.1
power_budget: 1
plants:
  - generate:
      count: 3
      name: "p{i}"
      model: scalar
      alpha: 1
      fading_rate: {list: [1, -2, 3]}
)");
  EXPECT_EQ(msg, "x.yaml:9: plants[0].generate.fading_rate.list[1]: expected a number > 0 (the rate lambda "
                 "of h ~ Exp(lambda)), got -2");
}

TEST(ScenarioIo, UnstabilisablePlantIsReportedAtItsLine) {
  const LoadedScenario sc = ParseScenario(R"(sample_period: 0.1
power_budget: 1
plants:
  - {name: ok, model: scalar, alpha: 1}
  - name: stuck
    model: scalar
    alpha: 1
    beta: 0
)", "u.yaml");
  const std::string msg = ErrorOf([&] { BuildSystem(sc); });
  EXPECT_EQ(msg.rfind("u.yaml:5: plants[1]: plant 'stuck': ", 0), 0u) << msg;
}

TEST(ScenarioIo, MissingFileIsAnInputError) {
  const std::string msg = ErrorOf([] { LoadScenario("/nonexistent/dir/scenario.yaml"); });
  EXPECT_EQ(msg.rfind("/nonexistent/dir/scenario.yaml: cannot open: ", 0), 0u) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos);
}

TEST(ScenarioIo, EmptyFileIsAnInputError) {
  EXPECT_EQ(ParseError(""), "x.yaml:1: expected a map of scenario keys (sample_period, power_budget, "
                            "plants, ...), got an empty file");
}

// Every file of tests/data/bad holds one mistake. Its first line says what the message must
// contain ("# expect: plants[0].Ac"); an optional second line "# line: N" pins the line number.
TEST(ScenarioIo, BadInputCorpus) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(TestDataPath("bad")))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  EXPECT_GE(files.size(), 25u);
  const std::regex expect_re(R"(^# expect: (.*\S)\s*$)");
  const std::regex line_re(R"(^# line: ([0-9]+)\s*$)");
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const std::string text = ReadFile(f);
    std::istringstream lines(text);
    std::string first, second;
    std::getline(lines, first);
    std::getline(lines, second);
    std::smatch m;
    ASSERT_TRUE(std::regex_match(first, m, expect_re)) << "first line must be '# expect: ...'";
    const std::string expected = m[1];
    std::string expected_line;
    if (std::regex_match(second, m, line_re)) expected_line = m[1];

    std::string msg;
    bool other_exception = false;
    try {
      const LoadedScenario sc = LoadScenario(f);
      BuildSystem(sc);
    } catch (const InputError& e) {
      msg = e.what();
    } catch (const std::exception& e) {
      other_exception = true;
      msg = e.what();
    }
    EXPECT_FALSE(other_exception) << "not an InputError: " << msg;
    ASSERT_FALSE(msg.empty()) << "no error for " << f;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    const std::regex head(std::regex_replace(f, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                          ":([0-9]+): .+");
    ASSERT_TRUE(std::regex_match(msg, m, head)) << msg;
    if (!expected_line.empty()) {
      EXPECT_EQ(m[1].str(), expected_line) << msg;
    }
    EXPECT_NE(msg.find(expected), std::string::npos) << "expected '" << expected << "' in: " << msg;
  }
}

}  // namespace
}  // namespace wcs::formats

// dp-table.txt (formats/dp_table.cc): the text reads back exactly, and every kind of bad content
// is refused with the file, the line and the key; a table of another scenario is refused.

#include "wcs/formats/dp_table.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/dp.h"

namespace wcs::testing {
namespace {

policy::DpTable SmallTable(const rl::System& system) {
  rl::DpOptions o;
  o.nodes = 6;
  o.fading_points = 2;
  o.noise_points = 3;
  o.action_points = 5;
  policy::DpTable t = rl::SolveDp(system, 3, o).table;
  t.scenario_hash = formats::ScenarioHash(system.spec());
  return t;
}

rl::System Dp2(const std::vector<std::string>& overrides = {}) {
  return formats::BuildSystem(formats::LoadScenario(SourcePath("scenarios/dp2.yaml"), overrides));
}

std::string ErrorOf(const std::string& text) {
  try {
    formats::ParseDpTable(text, "T.txt");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(DpTable, TextReadsBackExactly) {
  const rl::System system = Dp2();
  const policy::DpTable t = SmallTable(system);
  const std::string text = formats::DpTableText(t);
  const policy::DpTable u = formats::ParseDpTable(text, "T.txt");
  EXPECT_EQ(u.scenario, "dp2");
  EXPECT_EQ(u.scenario_hash, t.scenario_hash);
  EXPECT_EQ(u.horizon, 3);
  EXPECT_EQ(u.next_value, t.next_value);
  EXPECT_EQ(u.plants[1].a_open, t.plants[1].a_open);
  EXPECT_EQ(u.grid.axes[0].xi_max, t.grid.axes[0].xi_max);
  EXPECT_EQ(u.value, t.value);
  EXPECT_EQ(formats::DpTableText(u), text);
}

TEST(DpTable, BadContentNamesFileLineAndKey) {
  const std::string text = formats::DpTableText(SmallTable(Dp2()));
  EXPECT_EQ(ErrorOf(Replace(text, "format wcs-dp-table", "format other")),
            "T.txt:3: format: expected 'wcs-dp-table', got 'other'");
  EXPECT_EQ(ErrorOf(Replace(text, "format_version 1", "format_version 7")).rfind("T.txt:4: format_version: expected 1", 0), 0u);
  EXPECT_EQ(ErrorOf(Replace(text, "horizon 3", "horizon x")),
            "T.txt:8: horizon: expected an integer in [1, 100000], got 'x'");
  EXPECT_EQ(ErrorOf(Replace(text, "plants 2", "plants 3")), "T.txt:11: plants: expected an integer in [1, 2], got '3'");
  EXPECT_EQ(ErrorOf(Replace(text, "step 1\n", "step 1\nnan ")).find("T.txt:"), 0u);
  EXPECT_NE(ErrorOf(Replace(text, "step 1\n", "step 1\nnan ")).find(": step 1"), std::string::npos);
  EXPECT_NE(ErrorOf(text.substr(0, text.rfind('\n', text.size() / 2) + 1)).find("truncated?"), std::string::npos);
  EXPECT_NE(ErrorOf(text + "more\n").find("end: expected nothing after 'end'"), std::string::npos);
  EXPECT_EQ(ErrorOf(""), "T.txt:1: format: expected a line 'format ...', got the end of the file (truncated?)");
}

TEST(DpTable, LoadRefusesATableOfAnotherScenarioAndADirectory) {
  TempDir dir;
  const std::string path = dir / "dp-table.txt";
  {
    std::ofstream(path) << formats::DpTableText(SmallTable(Dp2()));
  }
  EXPECT_NO_THROW(formats::LoadDpTable(path, Dp2()));
  try {
    formats::LoadDpTable(path, Dp2({"power_budget=0.7"}));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":7: scenario_hash: expected this scenario's", 0), 0u) << e.what();
  }
  EXPECT_THROW(formats::LoadDpTable(dir.path(), Dp2()), InputError);
  EXPECT_THROW(formats::LoadDpTable(dir / "missing.txt", Dp2()), InputError);
}

}  // namespace
}  // namespace wcs::testing

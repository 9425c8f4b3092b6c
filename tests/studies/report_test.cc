// studies::WriteRunReport: report.html is one self-contained page with the run's facts, tables
// and (when drawn) embedded figures; the figure data files hold what the figures plot.

#include "wcs/studies/report.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"
#include "wcs/studies/figures.h"

namespace wcs::studies {
namespace {

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

rl::Evaluation SmallEvaluation(const rl::System& system) {
  rl::SimulationOptions o;
  o.episodes = 200;
  o.horizon = 20;
  o.seed = 5;
  return rl::EvaluateNamedPolicies(system, nullptr, {"equal", "control-aware"}, o);
}

TEST(WriteRunReport, WritesASelfContainedPageWithTheRunTablesAndScenario) {
  wcs::testing::TempDir tmp;
  const rl::System system = formats::BuildSystem(formats::LoadScenario(wcs::testing::SourcePath("scenarios/paper-noisy.yaml")));
  const rl::Evaluation ev = SmallEvaluation(system);
  const RunInfo info{"simulate", "wcs simulate scenarios/paper-noisy.yaml --out <x>", 0.25};
  const std::vector<std::string> drawn = WriteRunReport(tmp.path(), system, ev, info, GnuplotAvailable());
  const std::string html = Read(tmp / "report.html");
  for (const char* s : {"<!DOCTYPE html>", "id=\"run\"", "id=\"statistics\"", "id=\"per-plant\"", "id=\"scenario\"",
                        "wcs simulate scenarios/paper-noisy.yaml --out &lt;x&gt;", "0.25 s", "paper-noisy",
                        "ratio of means /control-aware"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  std::size_t images = 0;
  for (std::size_t at = html.find("src=\"data:image/png;base64,"); at != std::string::npos;
       at = html.find("src=\"data:image/png;base64,", at + 1))
    ++images;
  EXPECT_EQ(images, drawn.size());
  if (GnuplotAvailable()) {
    EXPECT_EQ(drawn.size(), 3u);
  }
  // The ECDF data: 1000 quantiles per policy plus the header, one row per plant.
  const std::string costs = Read(tmp / "fig-costs.csv");
  EXPECT_EQ(costs.rfind("fraction,equal,control-aware\n", 0), 0u);
  EXPECT_EQ(std::count(costs.begin(), costs.end(), '\n'), 1001);
  const std::string plants = Read(tmp / "fig-plants.csv");
  EXPECT_EQ(std::count(plants.begin(), plants.end(), '\n'), 1 + system.m());
}

TEST(WriteRunReport, WithoutFiguresDrawsNoneAndStillWritesTheReport) {
  wcs::testing::TempDir tmp;
  const rl::System system = formats::BuildSystem(formats::LoadScenario(wcs::testing::SourcePath("scenarios/paper-noisy.yaml")));
  const std::vector<std::string> drawn = WriteRunReport(tmp.path(), system, SmallEvaluation(system), RunInfo{}, false);
  EXPECT_TRUE(drawn.empty());
  EXPECT_TRUE(std::filesystem::exists(tmp / "report.html"));
  EXPECT_FALSE(std::filesystem::exists(tmp / "fig-cost-distribution.png"));
}

TEST(WriteReportPage, EmbedsTheFiguresThatExistAndEscapesTheBlocks) {
  wcs::testing::TempDir tmp;
  { std::ofstream(tmp / "fig-a.png", std::ios::binary) << "abc"; }  // "abc" is "YWJj" in base64
  ReportPage page;
  page.title = "wcs test: <x>";
  page.command_line = "wcs test --a 1";
  page.details = {{"seed", "7"}, {"time", "1.00 s"}};
  page.tables = {{"summary", "Summary", "a < b & c"}};
  page.figures = {"fig-a.png", "fig-missing.png"};
  page.inputs = {{"sweep", "Sweep file", "name: s"}};
  WriteReportPage(tmp.path(), page);
  const std::string html = Read(tmp / "report.html");
  EXPECT_NE(html.find("<title>wcs test: &lt;x&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("<code>wcs test --a 1</code>"), std::string::npos);
  EXPECT_NE(html.find("<tr><td>seed</td><td>7</td></tr>"), std::string::npos);
  EXPECT_NE(html.find("<pre id=\"summary\">a &lt; b &amp; c</pre>"), std::string::npos);
  EXPECT_NE(html.find("<figure id=\"fig-a\"><img alt=\"fig-a.png\" src=\"data:image/png;base64,YWJj\">"), std::string::npos);
  EXPECT_EQ(html.find("fig-missing"), std::string::npos);
  EXPECT_LT(html.find("id=\"fig-a\""), html.find("<pre id=\"sweep\">name: s</pre>"));
  EXPECT_NE(html.find("id=\"run\""), std::string::npos);
}

}  // namespace
}  // namespace wcs::studies

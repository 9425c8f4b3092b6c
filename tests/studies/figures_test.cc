// studies/figures: the palette every figure shares (distinct colours, stable assignment by name
// and index) and the labelled ticks of log axes.

#include "wcs/studies/figures.h"

#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/formats/output.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"

namespace wcs::studies {
namespace {

// CIELAB (D65) of "#rrggbb", written here from the sRGB and CIE 1976 definitions.
std::vector<double> Lab(const std::string& hex) {
  double rgb[3];
  for (int c = 0; c < 3; ++c) {
    const double v = std::stoi(hex.substr(1 + 2 * c, 2), nullptr, 16) / 255.0;
    rgb[c] = v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
  }
  const double X = (0.4124 * rgb[0] + 0.3576 * rgb[1] + 0.1805 * rgb[2]) / 0.95047;
  const double Y = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
  const double Z = (0.0193 * rgb[0] + 0.1192 * rgb[1] + 0.9505 * rgb[2]) / 1.08883;
  auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; };
  return {116 * f(Y) - 16, 500 * (f(X) - f(Y)), 200 * (f(Y) - f(Z))};
}

TEST(Palette, HasTwentyFourColoursEveryPairAtLeast25LabUnitsApart) {
  const std::vector<std::string>& p = Palette();
  ASSERT_EQ(p.size(), 24u);
  EXPECT_EQ(std::set<std::string>(p.begin(), p.end()).size(), 24u);
  for (std::size_t a = 0; a < p.size(); ++a) {
    const std::vector<double> la = Lab(p[a]);
    EXPECT_GE(la[0], 25.0) << p[a];  // visible on white, not black
    EXPECT_LE(la[0], 82.0) << p[a];
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      const std::vector<double> lb = Lab(p[b]);
      const double d = std::hypot(la[0] - lb[0], la[1] - lb[1], la[2] - lb[2]);
      EXPECT_GE(d, 25.0) << p[a] << " and " << p[b];
    }
  }
}

TEST(SeriesStyle, GivesEveryIndexUpTo120ItsOwnStyleAndTheSameStyleEachTime) {
  std::set<std::string> styles;
  for (std::size_t i = 0; i < 120; ++i) styles.insert(SeriesStyle(i));
  EXPECT_EQ(styles.size(), 120u);
  EXPECT_EQ(SeriesStyle(0), "lc rgb '#4e79a7' dt 1");
  EXPECT_EQ(SeriesStyle(24), "lc rgb '#4e79a7' dt 2");
  EXPECT_EQ(SeriesColour(23), Palette()[23]);
  EXPECT_EQ(SeriesStyle(7), SeriesStyle(7));
}

TEST(PolicyColours, KeepsTheBuiltinPoliciesColoursWhateverTheirOrder) {
  const std::vector<std::string> a = PolicyColours({"equal", "control-aware", "myopic-optimal"});
  const std::vector<std::string> b = PolicyColours({"learned", "myopic-optimal", "control-aware", "equal"});
  EXPECT_EQ(a[0], b[3]);
  EXPECT_EQ(a[1], b[2]);
  EXPECT_EQ(a[2], b[1]);
  EXPECT_EQ(b[0], Palette()[3]);  // the first colour no builtin took
  const std::vector<std::string> c = PolicyColours({"x", "control-aware", "y"});
  EXPECT_EQ(c[0], Palette()[0]);
  EXPECT_EQ(c[1], Palette()[1]);
  EXPECT_EQ(c[2], Palette()[2]);
  EXPECT_EQ(std::set<std::string>(c.begin(), c.end()).size(), 3u);
}

void ExpectInsideAndAscending(const std::vector<double>& t, double lo, double hi) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_GE(t[i], lo * (1 - 1e-12));
    EXPECT_LE(t[i], hi * (1 + 1e-12));
    if (i) {
      EXPECT_LT(t[i - 1], t[i]);
    }
  }
}

TEST(LogTicks, LabelsOneToTwelveAtOneTwoFiveAndTen) {
  EXPECT_EQ(LogTicks(1, 12), (std::vector<double>{1, 2, 5, 10}));
}

TEST(LogTicks, LabelsTwelveDecadesAtMostNineTimesAtPowersOfTen) {
  const std::vector<double> t = LogTicks(1, 1e12);
  EXPECT_GE(t.size(), 3u);
  EXPECT_LE(t.size(), 9u);
  ExpectInsideAndAscending(t, 1, 1e12);
  for (double v : t) EXPECT_NEAR(std::log10(v), std::round(std::log10(v)), 1e-12) << v;
}

TEST(LogTicks, LabelsFiveDecadesAtEveryPowerOfTen) {
  EXPECT_EQ(LogTicks(3e-3, 400), (std::vector<double>{0.01, 0.1, 1, 10, 100}));
}

TEST(LogTicks, LabelsANarrowRangeAtRoundValuesThreeOrMoreTimes) {
  EXPECT_EQ(LogTicks(0.9, 1.1), (std::vector<double>{0.9, 1, 1.1}));
  for (auto [lo, hi] : std::vector<std::pair<double, double>>{{0.5, 1.5}, {1.3, 1.33}, {120, 180}, {2, 9.9}, {0.61, 0.65}}) {
    const std::vector<double> t = LogTicks(lo, hi);
    EXPECT_GE(t.size(), 3u) << lo << ".." << hi;
    EXPECT_LE(t.size(), 11u) << lo << ".." << hi;
    ExpectInsideAndAscending(t, lo, hi);
  }
}

TEST(LogTicks, IsEmptyWithoutARange) {
  EXPECT_TRUE(LogTicks(0, 10).empty());
  EXPECT_TRUE(LogTicks(5, 5).empty());
  EXPECT_TRUE(LogTicks(1, INFINITY).empty());
}

TEST(LogAxisCommands, SetsTheLogScaleAndLabelsEveryTick) {
  const std::string s = LogAxisCommands("x", 1, 12);
  EXPECT_NE(s.find("set logscale x\n"), std::string::npos);
  EXPECT_NE(s.find("set xtics (\"1\" 1, \"2\" 2, \"5\" 5, \"10\" 10)"), std::string::npos) << s;
}

TEST(PanelMargins, TilesTheBoxWithEqualPanels) {
  EXPECT_EQ(PanelMargins(0, 0, 2, 2, 0.1, 0.9, 0.1, 0.9, 0.1, 0.2),
            "set lmargin at screen 0.1\nset rmargin at screen 0.45\nset tmargin at screen 0.9\nset bmargin at screen 0.6\n");
  EXPECT_EQ(PanelMargins(1, 1, 2, 2, 0.1, 0.9, 0.1, 0.9, 0.1, 0.2),
            "set lmargin at screen 0.55\nset rmargin at screen 0.9\nset tmargin at screen 0.4\nset bmargin at screen 0.1\n");
}

// The episode figures of reproduce (Figs. 4, 8, 9) draw from a real trajectory file: one key, the
// plants' styles, aligned panels.
TEST(EpisodeScripts, DrawFromATrajectoryFileWithOneKeyAndThePlantStyles) {
  const rl::System system = formats::BuildSystem(formats::LoadScenario(wcs::testing::SourcePath("scenarios/paper-noisy.yaml")));
  rl::SimulationOptions o;
  o.episodes = 1;
  o.horizon = 20;
  o.record_trajectory = true;
  const rl::Evaluation ev = rl::EvaluateNamedPolicies(system, nullptr, {"equal", "control-aware"}, o);
  wcs::testing::TempDir tmp;
  std::vector<std::string> plants, state_columns, csvs, titles;
  for (const auto& pm : system.plants()) {
    plants.push_back(pm.name);
    state_columns.push_back(formats::TrajectoryStateColumns(pm).front());
  }
  for (const auto& pe : ev.policies) {
    csvs.push_back("trajectory-" + pe.name + ".csv");
    titles.push_back(pe.name);
    formats::WriteFileAtomic(tmp / csvs.back(), formats::TrajectoryCsv(system, *pe.result.trajectory));
  }
  const std::string episode = EpisodeScript(csvs[0], plants, state_columns, 0, "episode 0");
  const std::string states = StatesByPolicyScript(csvs, titles, plants, state_columns, 0);
  for (const std::string* script : {&episode, &states}) {
    std::size_t keys = 0;
    for (std::size_t at = script->find("set key at screen"); at != std::string::npos; at = script->find("set key at screen", at + 1)) ++keys;
    EXPECT_EQ(keys, 1u);
    EXPECT_NE(script->find(SeriesStyle(9)), std::string::npos);  // plant 10 has its own colour
    EXPECT_EQ(script->find("layout"), std::string::npos);        // panels placed by PanelMargins
  }
  if (GnuplotAvailable()) {
    EXPECT_TRUE(RunGnuplot(tmp.path(), "fig-episode", episode));
    EXPECT_TRUE(RunGnuplot(tmp.path(), "fig-states-by-policy", states));
    EXPECT_GT(std::filesystem::file_size(tmp / "fig-episode.png"), 1000u);
    EXPECT_GT(std::filesystem::file_size(tmp / "fig-states-by-policy.png"), 1000u);
  }
}

}  // namespace
}  // namespace wcs::studies

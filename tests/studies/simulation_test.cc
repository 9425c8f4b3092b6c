// studies/simulation: the episodes of --trajectories (parsing, best and worst of the reference,
// one entry per episode) and their trajectories, rerun on the evaluation's random draws.

#include "wcs/studies/simulation.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/presets.h"
#include "wcs/studies/figures.h"
#include "wcs/studies/report.h"

namespace wcs::studies {
namespace {

std::string ErrorOf(const std::string& text, int episodes) {
  try {
    ParseTrajectoryList("--trajectories", text, episodes);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ParseTrajectoryList, ReadsIndicesBestAndWorstInTheirOrder) {
  const std::vector<TrajectoryChoice> c = ParseTrajectoryList("--trajectories", "0, 17,best,worst", 100);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].kind, TrajectoryChoice::kIndex);
  EXPECT_EQ(c[0].episode, 0);
  EXPECT_EQ(c[1].episode, 17);
  EXPECT_EQ(c[2].kind, TrajectoryChoice::kBest);
  EXPECT_EQ(c[3].kind, TrajectoryChoice::kWorst);
}

TEST(ParseTrajectoryList, RefusesABadEntryNamingTheFlagAndTheEntry) {
  EXPECT_EQ(ErrorOf("0,x", 100), "--trajectories: expected an episode index 0..99, best or worst, got 'x' in '0,x'");
  EXPECT_EQ(ErrorOf("100", 100), "--trajectories: expected an episode index 0..99, best or worst, got '100' in '100'");
  EXPECT_EQ(ErrorOf("-1", 100), "--trajectories: expected an episode index 0..99, best or worst, got '-1' in '-1'");
  EXPECT_EQ(ErrorOf("1,,2", 100), "--trajectories: expected an episode index 0..99, best or worst, got an empty entry in '1,,2'");
  EXPECT_EQ(ErrorOf("", 100), "--trajectories: expected an episode index 0..99, best or worst, got an empty entry in ''");
  EXPECT_EQ(ErrorOf("worst,3,worst", 100), "--trajectories: 'worst' is listed twice in 'worst,3,worst'");
  EXPECT_EQ(ErrorOf("07,7", 100), "--trajectories: '7' is listed twice in '07,7'");
  EXPECT_EQ(ErrorOf("99999999999", 100), "--trajectories: expected an episode index 0..99, best or worst, got '99999999999' in '99999999999'");
}

class Trajectories : public ::testing::Test {
 protected:
  Trajectories()
      : system_(formats::BuildSystem(formats::LoadScenario(wcs::testing::SourcePath("scenarios/paper-noisy.yaml")))) {
    rl::SimulationOptions o;
    o.episodes = 300;
    o.horizon = 25;
    o.seed = 9;
    o.threads = 2;
    ev_ = rl::EvaluateNamedPolicies(system_, nullptr, names_, o);
  }
  const std::vector<std::string> names_ = {"equal", "control-aware", "myopic-optimal"};
  rl::System system_;
  rl::Evaluation ev_;
};

TEST_F(Trajectories, BestAndWorstAreTheReferencePolicysLeastAndLargestCost) {
  const Eigen::VectorXd& c = ev_.Find("control-aware")->result.cost;
  Eigen::Index best, worst;
  c.minCoeff(&best);
  c.maxCoeff(&worst);
  const std::vector<ChosenEpisode> chosen =
      ResolveTrajectories(ParseTrajectoryList("--trajectories", "best,5,worst," + std::to_string(worst), 300), ev_);
  ASSERT_EQ(chosen.size(), 3u);  // worst named twice: one entry
  EXPECT_EQ(chosen[0].episode, best);
  EXPECT_EQ(chosen[0].label, "best of control-aware");
  EXPECT_EQ(chosen[1].episode, 5);
  EXPECT_EQ(chosen[2].episode, worst);
  EXPECT_EQ(chosen[2].label, "worst of control-aware, " + std::to_string(worst));
}

TEST_F(Trajectories, ARerunEpisodeCostsWhatItCostInTheEvaluationUnderEveryPolicy) {
  const std::vector<ChosenEpisode> chosen = {{0, "0"}, {137, "137"}, {299, "299"}};
  const std::vector<EpisodeTrajectories> et = RecordTrajectories(system_, nullptr, names_, ev_, chosen);
  ASSERT_EQ(et.size(), 3u);
  for (const EpisodeTrajectories& e : et) {
    ASSERT_EQ(e.trajectories.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      const double expected = ev_.policies[k].result.cost[e.chosen.episode];
      EXPECT_NEAR(e.trajectories[k].stage_cost.sum(), expected, 1e-9 * expected) << names_[k] << " episode " << e.chosen.episode;
      // Common random numbers: the same fading under every policy.
      EXPECT_EQ(e.trajectories[k].h, e.trajectories[0].h);
    }
  }
  EXPECT_NE(et[0].trajectories[0].x.col(0), et[1].trajectories[0].x.col(0));
}

TEST_F(Trajectories, AreWrittenPerPolicyAndEpisodeWithAnIndexAndAFigureDataFile) {
  wcs::testing::TempDir tmp;
  const std::vector<EpisodeTrajectories> et = RecordTrajectories(system_, nullptr, names_, ev_, {{0, "0"}, {42, "42"}});
  WriteTrajectories(tmp.path(), system_, ev_, et);
  for (const std::string& name : names_) {
    EXPECT_TRUE(std::filesystem::exists(tmp / TrajectoryFileName(name, 0)));
    EXPECT_TRUE(std::filesystem::exists(tmp / ("trajectory-" + name + "-episode-42.csv")));
  }
  EXPECT_EQ(TrajectoryFileName("equal", 0), "trajectory-equal.csv");
  std::ifstream in(tmp / "trajectories.csv");
  std::string header, first, second;
  std::getline(in, header);
  std::getline(in, first);
  std::getline(in, second);
  EXPECT_EQ(header, "choice,episode,equal.cost,control-aware.cost,myopic-optimal.cost");
  EXPECT_EQ(second.rfind("\"42\",42,", 0), 0u) << second;
  const std::vector<std::string> drawn = WriteRunReport(tmp.path(), system_, ev_, RunInfo{"simulate", "x", 0.1}, GnuplotAvailable(), et);
  EXPECT_TRUE(std::filesystem::exists(tmp / "fig-trajectory-42.csv"));
  if (GnuplotAvailable()) {
    EXPECT_EQ(drawn.size(), 5u);
    EXPECT_TRUE(std::filesystem::exists(tmp / "fig-trajectory-42.png"));
  }
  std::ifstream html(tmp / "report.html");
  std::stringstream ss;
  ss << html.rdbuf();
  EXPECT_NE(ss.str().find("id=\"trajectories\""), std::string::npos);
}

// With more plants than a figure can show, the trajectory figure draws 12 of them, evenly spaced
// (the first and the last among them), and its data file holds only those.
TEST(TrajectoryFigure, DrawsTwelveEvenlySpacedPlantsOfThirtyOne) {
  const rl::System system(rl::PaperScenario(rl::PaperExperiment::kNoisy, 31));
  const std::vector<std::string> names = {"equal", "control-aware"};
  rl::SimulationOptions o;
  o.episodes = 20;
  o.horizon = 6;
  o.seed = 3;
  o.threads = 1;
  const rl::Evaluation ev = rl::EvaluateNamedPolicies(system, nullptr, names, o);
  const std::vector<EpisodeTrajectories> et = RecordTrajectories(system, nullptr, names, ev, {{4, "4"}});
  wcs::testing::TempDir tmp;
  WriteRunReport(tmp.path(), system, ev, RunInfo{"simulate", "x", 0.1}, GnuplotAvailable(), et);
  std::ifstream csv(tmp / "fig-trajectory-4.csv");
  std::string header;
  std::getline(csv, header);
  // round(j * 30 / 11), j = 0..11: plants 1, 4, 6, 9, 12, 15, 17, 20, 23, 26, 28, 31 of p1..p31.
  std::string want = "time";
  const int picked[] = {1, 4, 6, 9, 12, 15, 17, 20, 23, 26, 28, 31};
  for (const char* field : {".dx", ".p"})
    for (const std::string& n : names)
      for (int i : picked) want += "," + n + ".p" + std::to_string(i) + field;
  for (int i : picked) want += ",p" + std::to_string(i) + ".h";
  EXPECT_EQ(header, want);
  if (!GnuplotAvailable()) GTEST_SKIP() << "the figure's script is written only where gnuplot draws it";
  std::ifstream gp(tmp / "fig-trajectory-4.gp");
  std::stringstream script;
  script << gp.rdbuf();
  EXPECT_NE(script.str().find("12 of the 31 plants (evenly spaced)"), std::string::npos);
  // 3 rows x 2 policies x 12 curves.
  std::size_t curves = 0;
  for (std::size_t at = script.str().find("every ::1"); at != std::string::npos; at = script.str().find("every ::1", at + 1)) ++curves;
  EXPECT_EQ(curves, 72u);
}

}  // namespace
}  // namespace wcs::studies

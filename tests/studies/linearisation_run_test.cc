// The linearisation study as a whole: the cross-check's paired gaps (zero against itself, equal to
// RelativeGap of the evaluations), crosscheck.csv, the order line, summary.json and the report of
// a run without training, and the output folder.

#include "wcs/studies/linearisation_run.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"

namespace wcs::studies {
namespace {

namespace fs = std::filesystem;

rl::System NonlinearPendulums() {
  formats::LoadedScenario s = formats::LoadScenario(wcs::testing::SourcePath("scenarios/pendulum-linearised.yaml"));
  s.spec = StudyVariant(s.spec, rl::Dynamics::kNonlinear, 1.0);
  return formats::BuildSystem(s);
}

StudyOptions SmallStudy() {
  StudyOptions o;
  o.amplitudes = {0.05, 0.2};
  o.noise_scales = {0.0, 1.0};
  o.episodes = 8;
  o.horizon = 10;
  o.seed = 5;
  return o;
}

TEST(CrossCheck, GapsArePairedRelativeGapsAndZeroAgainstThemselves) {
  const rl::System system = NonlinearPendulums();
  const ValidityRegion region = DefaultValidityRegion(system);
  const StudyOptions o = SmallStudy();
  const auto equal = rl::MakePolicy("equal", system), aware = rl::MakePolicy("control-aware", system);
  std::vector<double> done;
  const std::vector<CrossCheckRow> rows =
      CrossCheck(system, {{"equal", equal.get()}, {"aware-as-trained", aware.get()}, {"control-aware", aware.get()}}, 2, 1, region, o,
                 [&](double a) { done.push_back(a); });
  EXPECT_EQ(done, o.amplitudes);
  ASSERT_EQ(rows.size(), 6u);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k].amplitude, o.amplitudes[k / 3]);
    EXPECT_EQ(rows[k].summary.episodes, o.episodes);
    EXPECT_GE(rows[k].left, 0.0);
  }
  EXPECT_EQ(rows[2].to_heuristic.gap, 0.0);
  EXPECT_EQ(rows[1].to_trained_nonlinear.gap, 0.0);
  EXPECT_EQ(rows[1].to_heuristic.gap, 0.0) << "the same policy on common random numbers";
  const AmplitudeEvaluation e = EvaluateAtAmplitude(system, *equal, region, o.amplitudes[0], o);
  const AmplitudeEvaluation c = EvaluateAtAmplitude(system, *aware, region, o.amplitudes[0], o);
  std::vector<unsigned char> excl(o.episodes);
  for (int k = 0; k < o.episodes; ++k) excl[k] = e.diverged[k] || c.diverged[k];
  const PairedGap g = RelativeGap(e.cost, c.cost, excl);
  EXPECT_EQ(rows[0].to_heuristic.gap, g.gap);
  EXPECT_EQ(rows[0].to_heuristic.std_error, g.std_error);
  EXPECT_EQ(rows[0].summary.mean, rl::Summarise(e.cost, e.diverged).mean);
  // The statistics of every summary, against control-aware: equal to ComputeStatistics of the
  // three policies' costs, and a ratio of exactly 1 for the same policy on common random numbers.
  const AmplitudeEvaluation t = EvaluateAtAmplitude(system, *aware, region, o.amplitudes[0], o);
  const rl::Statistics st = rl::ComputeStatistics({e.cost, t.cost, c.cost}, {e.diverged, t.diverged, c.diverged}, 2,
                                                  StudyStatisticsOptions(o));
  EXPECT_EQ(rows[0].statistics.mean_ci.lower, st.policies[0].mean_ci.lower);
  EXPECT_EQ(rows[0].statistics.quantile_99, st.policies[0].quantile_99);
  EXPECT_EQ(rows[0].to_heuristic_paired.ratio_ci.upper, st.paired[0].ratio_ci.upper);
  EXPECT_EQ(rows[0].to_heuristic_paired.win_rate, st.paired[0].win_rate);
  EXPECT_EQ(rows[1].to_heuristic_paired.ratio, 1.0);
  EXPECT_EQ(rows[1].to_heuristic_paired.win_rate, 0.5) << "every episode a tie";

  const std::string csv = CrossCheckCsv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "amplitude,policy,episodes,diverged,mean,std_error,median,gap_to_control_aware,gap_to_control_aware_se,"
            "gap_to_trained_nonlinear,gap_to_trained_nonlinear_se,left_region,mean_lower,mean_upper,quantile_90,quantile_99,"
            "ratio_to_control_aware,ratio_to_control_aware_lower,ratio_to_control_aware_upper,win_rate_vs_control_aware");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
  EXPECT_NE(csv.find("\n0.2,control-aware,8,"), std::string::npos) << csv;
}

TEST(OrderLine, IsTheLogLogSlopeOfTheRmsErrorToThreeDecimals) {
  std::vector<StudyPoint> points(3);
  for (int k = 0; k < 3; ++k) {
    points[k].noise_scale = 0.5;
    points[k].amplitude = std::pow(2.0, k);
    points[k].rms_error = std::pow(2.0, 2 * k);  // slope 2
  }
  EXPECT_EQ(OrderLine(points, 0.5), "noise scale 0.5: least-squares slope of log(RMS error) on log(amplitude) = 2.000\n");
}

TEST(LinearisationStudyRun, WithoutCrossCheckWritesTheStudySummaryAndReport) {
  const rl::System system = NonlinearPendulums();
  const auto aware = rl::MakePolicy("control-aware", system);
  LinearisationStudyConfig config;
  config.system = &system;
  config.policy = aware.get();
  config.policy_label = "control-aware";
  config.scenario_file = "pendulum-linearised.yaml";
  config.overrides = {"power_budget=4"};
  config.region = DefaultValidityRegion(system);
  config.options = SmallStudy();
  config.sigma_ref = InitialScaleReference(system);
  config.crosscheck = false;
  std::vector<std::string> lines;
  LinearisationStudyResult r = RunLinearisationStudy(config, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_EQ(r.points.size(), 4u);
  EXPECT_TRUE(r.rows.empty());
  EXPECT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "linearisation-study: 4 points x 8 episodes x 10 steps, nonlinear (CVODE) and linearised");

  const nlohmann::json j = nlohmann::json::parse(LinearisationStudyJson(config, r));
  EXPECT_EQ(j["command"], "linearisation-study");
  EXPECT_EQ(j["overrides"], nlohmann::json::array({"power_budget=4"}));
  EXPECT_EQ(j["amplitudes"], nlohmann::json::array({0.05, 0.2}));
  EXPECT_EQ(j["seed"], 5);
  EXPECT_EQ(j["sigma_ref"].get<double>(), config.sigma_ref);
  EXPECT_EQ(j["allocation"], "own");
  EXPECT_TRUE(j["slopes"].contains("0"));
  EXPECT_TRUE(j["slopes"].contains("1"));
  EXPECT_FALSE(j.contains("crosscheck"));
  EXPECT_EQ(j["resolved_scenario"], formats::ResolvedScenarioYaml(system.spec()));
  // Every point carries the statistics of every other summary: the two loops' means with their
  // bootstrap intervals, medians and quantiles, and the paired ratio nonlinear / linearised.
  ASSERT_EQ(j["points"].size(), 4u);
  EXPECT_EQ(j["interval"]["reference"], "linearised");
  EXPECT_EQ(j["interval"]["seed"], 5);
  for (std::size_t k = 0; k < 4; ++k) {
    const nlohmann::json& q = j["points"][k];
    const StudyPoint& p = r.points[k];
    EXPECT_EQ(q["nonlinear"]["mean"].get<double>(), p.cost_nonlinear.mean);
    EXPECT_EQ(q["linearised"]["median"].get<double>(), p.cost_linearised.median);
    EXPECT_LE(q["nonlinear"]["mean_ci"][0].get<double>(), p.cost_nonlinear.mean);
    EXPECT_GE(q["nonlinear"]["mean_ci"][1].get<double>(), p.cost_nonlinear.mean);
    EXPECT_TRUE(q["nonlinear"].contains("quantile_90") && q["nonlinear"].contains("quantile_99"));
    EXPECT_DOUBLE_EQ(q["paired"]["ratio"].get<double>() - 1.0, p.relative_gap);
    EXPECT_LE(q["paired"]["ratio_ci"][0].get<double>(), q["paired"]["ratio"].get<double>());
    EXPECT_GE(q["paired"]["ratio_ci"][1].get<double>(), q["paired"]["ratio"].get<double>());
    EXPECT_TRUE(q["paired"].contains("win_rate"));
  }

  const fs::path dir = fs::temp_directory_path() / ("wcs-linrun-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  WriteLinearisationStudy(dir.string(), config, &r);
  for (const char* f : {"scenario.yaml", "study.csv", "fig-linearisation.csv", "summary.json"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "crosscheck.csv"));
  const std::string report = LinearisationStudyReport(dir.string(), config, r);
  EXPECT_EQ(report.rfind("scenario pendulum-linearised: 4 plants, 8 episodes x 10 steps per point, seed 5", 0), 0u) << report;
  EXPECT_NE(report.find(OrderLine(r.points, 1.0)), std::string::npos);
  for (const char* column : {"J nonlinear", "95% CI", "median", "q90", "q99", "J nl / J lin", "nl wins"})
    EXPECT_NE(report.find(column), std::string::npos) << column << " in " << report;
  EXPECT_NE(report.find("95% intervals: percentile bootstrap, 2000 resamples"), std::string::npos) << report;
  const std::string csv = wcs::testing::ReadFile((dir / "study.csv").string());
  EXPECT_NE(csv.find(",packet_disagreement,nonlinear.mean_lower,nonlinear.mean_upper,nonlinear.median,nonlinear.quantile_90,"
                     "nonlinear.quantile_99,linearised.mean_lower"),
            std::string::npos) << csv.substr(0, csv.find('\n'));
  EXPECT_NE(csv.find(",ratio,ratio_lower,ratio_upper,win_rate_nonlinear\n"), std::string::npos);
  EXPECT_EQ(report.find("cross-check"), std::string::npos);
  EXPECT_NE(report.find("results written to " + dir.string()), std::string::npos);
  fs::remove_all(dir);
}

TEST(LinearisationStudyRun, ReportHtmlIsSelfContainedWithTheStudyTableAndTheResolvedScenario) {
  const rl::System system = NonlinearPendulums();
  const auto aware = rl::MakePolicy("control-aware", system);
  LinearisationStudyConfig config;
  config.system = &system;
  config.policy = aware.get();
  config.policy_label = "control-aware";
  config.region = DefaultValidityRegion(system);
  config.options = SmallStudy();
  config.sigma_ref = InitialScaleReference(system);
  config.crosscheck = false;
  LinearisationStudyResult r = RunLinearisationStudy(config, {});
  const fs::path dir = fs::temp_directory_path() / ("wcs-linrun-report-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  WriteLinearisationStudy(dir.string(), config, &r);
  WriteLinearisationReport(dir.string(), "OUT", config, r, "wcs linearisation-study x.yaml --amplitudes 0.05,0.2", {1.5});
  ASSERT_TRUE(fs::exists(dir / "report.html"));
  const std::string html = wcs::testing::ReadFile((dir / "report.html").string());
  for (const char* id : {"id=\"run\"", "id=\"study\"", "id=\"scenario\""}) EXPECT_NE(html.find(id), std::string::npos) << id;
  EXPECT_EQ(html.find("id=\"crosscheck\""), std::string::npos);
  EXPECT_NE(html.find("wcs linearisation-study x.yaml --amplitudes 0.05,0.2"), std::string::npos);
  EXPECT_NE(html.find("1.50 s (study"), std::string::npos);
  EXPECT_NE(html.find("J nl / J lin"), std::string::npos);
  EXPECT_NE(html.find("results written to OUT"), std::string::npos);
  // Every src is a data URI; the figure is embedded exactly when it was drawn.
  for (std::size_t at = html.find("src=\""); at != std::string::npos; at = html.find("src=\"", at + 1))
    EXPECT_EQ(html.compare(at, 10, "src=\"data:"), 0) << html.substr(at, 40);
  EXPECT_EQ(html.find("id=\"fig-linearisation\"") != std::string::npos, r.figure);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wcs::studies

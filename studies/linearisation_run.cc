#include "wcs/studies/linearisation_run.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <sstream>

#include "formats/json.h"
#include "wcs/common/check.h"
#include "wcs/common/simd.h"
#include "wcs/formats/output.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/studies/figures.h"
#include "wcs/studies/report.h"
#include "wcs/version.h"

namespace wcs::studies {

namespace {

std::string Printf(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Printf(const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return buf;
}

formats::Json IntervalJson(const rl::Interval& i) {
  return formats::Json::array({formats::JsonValue(i.lower), formats::JsonValue(i.upper)});
}

// One loop's or policy's statistics, the fields of every summary (docs/statistics.md).
formats::Json CostJson(const rl::CostStatistics& c) {
  using formats::JsonValue;
  formats::Json j;
  j["episodes"] = c.summary.episodes;
  j["diverged"] = c.summary.diverged;
  j["mean"] = JsonValue(c.summary.mean);
  j["mean_ci"] = IntervalJson(c.mean_ci);
  j["std_error"] = JsonValue(c.summary.std_error);
  j["median"] = JsonValue(c.summary.median);
  j["quantile_90"] = JsonValue(c.quantile_90);
  j["quantile_99"] = JsonValue(c.quantile_99);
  j["mean_log_cost"] = JsonValue(c.mean_log);
  j["worst_1pct_share"] = JsonValue(c.worst_1pct_share);
  return j;
}

formats::Json PairedJson(const rl::PairedStatistics& ps, const std::string& reference) {
  using formats::JsonValue;
  formats::Json j;
  j["reference"] = reference;
  j["pairs"] = ps.pairs;
  j["difference"] = JsonValue(ps.difference);
  j["difference_ci"] = IntervalJson(ps.difference_ci);
  j["ratio"] = JsonValue(ps.ratio);
  j["ratio_ci"] = IntervalJson(ps.ratio_ci);
  j["win_rate"] = JsonValue(ps.win_rate);
  return j;
}

// "[lo, hi]" with `digits` significant digits.
std::string IntervalText(const rl::Interval& i) { return Printf("[%.5g, %.5g]", i.lower, i.upper); }

// A table for the terminal: every column as wide as its widest cell or header, never cut.
std::string Table(const std::vector<std::vector<std::string>>& rows, std::size_t left_aligned = 0) {
  std::vector<std::size_t> width;
  for (const auto& r : rows)
    for (std::size_t c = 0; c < r.size(); ++c) {
      if (width.size() <= c) width.push_back(0);
      width[c] = std::max(width[c], r[c].size());
    }
  std::string out;
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size(); ++c) {
      const std::string pad(width[c] - r[c].size(), ' ');
      out += (c ? "  " : "") + (c < left_aligned ? r[c] + pad : pad + r[c]);
    }
    out += "\n";
  }
  return out;
}

}  // namespace

std::vector<CrossCheckRow> CrossCheck(const rl::System& system, const std::vector<NamedPolicy>& policies,
                                      std::size_t heuristic, std::size_t trained_nonlinear, const ValidityRegion& region,
                                      const StudyOptions& options, const std::function<void(double amplitude)>& done) {
  WCS_CHECK(heuristic < policies.size() && trained_nonlinear < policies.size(), "CrossCheck: reference index out of range");
  std::vector<CrossCheckRow> rows;
  for (double a : options.amplitudes) {
    std::vector<AmplitudeEvaluation> evs;
    for (const NamedPolicy& p : policies) evs.push_back(EvaluateAtAmplitude(system, *p.policy, region, a, options));
    std::vector<rl::Vector> costs;
    std::vector<std::vector<unsigned char>> diverged;
    for (const AmplitudeEvaluation& ev : evs) {
      costs.push_back(ev.cost);
      diverged.push_back(ev.diverged);
    }
    const rl::Statistics st =
        rl::ComputeStatistics(costs, diverged, static_cast<int>(heuristic), StudyStatisticsOptions(options));
    for (std::size_t j = 0; j < policies.size(); ++j) {
      CrossCheckRow row;
      row.amplitude = a;
      row.policy = policies[j].name;
      row.summary = rl::Summarise(evs[j].cost, evs[j].diverged);
      row.statistics = st.policies[j];
      row.to_heuristic_paired = st.paired[j];
      auto paired = [&](const AmplitudeEvaluation& ref) {
        std::vector<unsigned char> excl(options.episodes);
        for (int e = 0; e < options.episodes; ++e)
          excl[e] = evs[j].diverged[e] || ref.diverged[e] || !std::isfinite(evs[j].cost[e]) || !std::isfinite(ref.cost[e]);
        return RelativeGap(evs[j].cost, ref.cost, excl);
      };
      row.to_heuristic = paired(evs[heuristic]);
      row.to_trained_nonlinear = paired(evs[trained_nonlinear]);
      long long left = 0;
      for (unsigned char f : evs[j].left) left += f;
      row.left = region.empty() ? NAN : static_cast<double>(left) / options.episodes;
      rows.push_back(row);
    }
    if (done) done(a);
  }
  return rows;
}

std::string CrossCheckCsv(const std::vector<CrossCheckRow>& rows) {
  using formats::FormatDouble;
  std::ostringstream os;
  os << "amplitude,policy,episodes,diverged,mean,std_error,median,gap_to_control_aware,gap_to_control_aware_se,"
        "gap_to_trained_nonlinear,gap_to_trained_nonlinear_se,left_region,mean_lower,mean_upper,quantile_90,quantile_99,"
        "ratio_to_control_aware,ratio_to_control_aware_lower,ratio_to_control_aware_upper,win_rate_vs_control_aware\n";
  for (const CrossCheckRow& r : rows)
    os << FormatDouble(r.amplitude) << "," << r.policy << "," << r.summary.episodes << "," << r.summary.diverged << ","
       << FormatDouble(r.summary.mean) << "," << FormatDouble(r.summary.std_error) << "," << FormatDouble(r.summary.median) << ","
       << FormatDouble(r.to_heuristic.gap) << "," << FormatDouble(r.to_heuristic.std_error) << ","
       << FormatDouble(r.to_trained_nonlinear.gap) << "," << FormatDouble(r.to_trained_nonlinear.std_error) << ","
       << FormatDouble(r.left) << "," << FormatDouble(r.statistics.mean_ci.lower) << "," << FormatDouble(r.statistics.mean_ci.upper)
       << "," << FormatDouble(r.statistics.quantile_90) << "," << FormatDouble(r.statistics.quantile_99) << ","
       << FormatDouble(r.to_heuristic_paired.ratio) << "," << FormatDouble(r.to_heuristic_paired.ratio_ci.lower) << ","
       << FormatDouble(r.to_heuristic_paired.ratio_ci.upper) << "," << FormatDouble(r.to_heuristic_paired.win_rate) << "\n";
  return os.str();
}

std::string OrderLine(const std::vector<StudyPoint>& points, double scale) {
  std::vector<double> a, e;
  for (const StudyPoint& p : points)
    if (p.noise_scale == scale) {
      a.push_back(p.amplitude);
      e.push_back(p.rms_error);
    }
  return "noise scale " + formats::FormatDouble(scale) + ": least-squares slope of log(RMS error) on log(amplitude) = " +
         Printf("%.3f", LogLogSlope(a, e, 0.0, INFINITY)) + "\n";
}

LinearisationStudyResult RunLinearisationStudy(const LinearisationStudyConfig& config,
                                               const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  const rl::System& system = *config.system;
  const StudyOptions& so = config.options;
  LinearisationStudyResult r;
  const int n_points = static_cast<int>(so.amplitudes.size() * so.noise_scales.size());
  say(Printf("linearisation-study: %d points x %d episodes x %d steps, nonlinear (CVODE) and linearised", n_points, so.episodes,
             so.horizon));
  for (double s : so.noise_scales) {
    StudyOptions one = so;
    one.noise_scales = {s};
    for (double a : so.amplitudes) {
      one.amplitudes = {a};
      r.points.push_back(StudyLinearisationError(system.spec(), *config.policy, config.region, one).front());
      say(Printf("  point %zu/%d: amplitude %g, noise scale %g: RMS error %.3g, relative cost gap %.3g", r.points.size(), n_points,
                 a, s, r.points.back().rms_error, r.points.back().relative_gap));
    }
  }
  if (config.crosscheck) RunCrossCheck(config, 0.0, &r, progress);
  return r;
}

void RunCrossCheck(const LinearisationStudyConfig& config, double study_seconds, LinearisationStudyResult* result,
                   const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  const rl::System& system = *config.system;
  const StudyOptions& so = config.options;
  LinearisationStudyResult& r = *result;
  const rl::TrainOptions& tl = config.train_linearised.learner.train;
  const rl::TrainOptions& tn = config.train_nonlinear.learner.train;
  // Episode-steps of the study (each point simulates both models) and of the cross-check (two
  // trainings, then every amplitude evaluated for three policies on the nonlinear plant).
  const double study_steps = 2.0 * static_cast<double>(r.points.size()) * so.episodes * so.horizon;
  const double cross_steps = static_cast<double>(tl.iterations) * tl.episodes * tl.horizon +
                             static_cast<double>(tn.iterations) * tn.episodes * tn.horizon +
                             3.0 * static_cast<double>(so.amplitudes.size()) * so.episodes * so.horizon;
  if (study_seconds > 0 && study_steps > 0)
    say(Printf("cross-check: 2 trainings of %d iterations x %d episodes x %d steps, then %zu evaluations; expected about "
               "%.0f s (the study's %.1f s scaled by episode-steps, pre-training not counted)",
               tl.iterations, tl.episodes, tl.horizon, so.amplitudes.size(), study_seconds * cross_steps / study_steps,
               study_seconds));
  // The cross-check: a policy trained on each model, both evaluated on the nonlinear plant.
  auto trace = [&](const char* what, int total) {
    return [what, total, &say](const rl::IterationStats& s) {
      const int done = s.iteration + 1, every = std::max(1, total / 10);
      if (done % every == 0 || done == total)
        say(Printf("  training on the %s model: iteration %d/%d, mean cost %.4g", what, done, total, s.mean_cost));
    };
  };
  r.trained_linearised = RunTrainJob(config.train_linearised, trace("linearised", tl.iterations));
  r.trained_nonlinear = RunTrainJob(config.train_nonlinear, trace("nonlinear", tn.iterations));
  const auto heuristic = rl::MakePolicy("control-aware", system);
  r.rows = CrossCheck(system,
                      {{"trained-linearised", r.trained_linearised.policy.get()},
                       {"trained-nonlinear", r.trained_nonlinear.policy.get()},
                       {"control-aware", heuristic.get()}},
                      /*heuristic=*/2, /*trained_nonlinear=*/1, config.region, so,
                      [&](double a) { say(Printf("  cross-check evaluated at amplitude %g", a)); });
}

std::string LinearisationStudyJson(const LinearisationStudyConfig& config, const LinearisationStudyResult& r) {
  using formats::JsonValue;
  const rl::System& system = *config.system;
  const StudyOptions& so = config.options;
  formats::Json j;
  j["wcs_version"] = WCS_VERSION;
  j["simd_target"] = simd::ActiveName();  // the kernels' instruction set (wcs/common/simd.h)
  j["command"] = "linearisation-study";
  j["scenario"] = system.spec().name;
  j["scenario_file"] = config.scenario_file;
  j["overrides"] = config.overrides;
  j["seed"] = so.seed;
  j["episodes"] = so.episodes;
  j["horizon"] = so.horizon;
  j["amplitudes"] = formats::JsonArray(so.amplitudes);
  j["noise_scales"] = formats::JsonArray(so.noise_scales);
  j["sigma_ref"] = JsonValue(config.sigma_ref);
  j["policy"] = config.policy_label;
  j["allocation"] = ToString(so.allocation);
  j["validity"] = config.region.text;
  formats::Json slopes = formats::Json::object();
  for (double scale : so.noise_scales) {
    std::vector<double> a, rms, mx, gap;
    for (const StudyPoint& p : r.points)
      if (p.noise_scale == scale) {
        a.push_back(p.amplitude);
        rms.push_back(p.rms_error);
        mx.push_back(p.max_error);
        gap.push_back(std::abs(p.relative_gap));
      }
    formats::Json& s = slopes[formats::FormatDouble(scale)];
    s["rms_error"] = JsonValue(LogLogSlope(a, rms, 0.0, INFINITY));
    s["max_error"] = JsonValue(LogLogSlope(a, mx, 0.0, INFINITY));
    s["abs_relative_gap"] = JsonValue(LogLogSlope(a, gap, 0.0, INFINITY));
  }
  j["slopes"] = std::move(slopes);
  const rl::StatisticsOptions st = StudyStatisticsOptions(so);
  j["interval"] = {{"method", rl::ToString(st.method)}, {"level", st.level}, {"resamples", st.resamples}, {"seed", st.seed},
                   {"reference", "linearised"}};
  formats::Json points = formats::Json::array();
  for (const StudyPoint& p : r.points) {
    formats::Json q;
    q["amplitude"] = JsonValue(p.amplitude);
    q["noise_scale"] = JsonValue(p.noise_scale);
    q["episodes"] = p.episodes;
    q["excluded"] = p.excluded;
    q["rms_error"] = JsonValue(p.rms_error);
    q["max_error"] = JsonValue(p.max_error);
    q["relative_gap"] = JsonValue(p.relative_gap);
    q["relative_gap_se"] = JsonValue(p.relative_gap_se);
    q["left_region"] = {{"nonlinear", JsonValue(p.left_nonlinear)}, {"linearised", JsonValue(p.left_linearised)}};
    q["packet_disagreement"] = JsonValue(p.packet_disagreement);
    if (p.statistics.policies.size() == 2) {
      q["nonlinear"] = CostJson(p.statistics.policies[0]);
      q["linearised"] = CostJson(p.statistics.policies[1]);
      q["paired"] = PairedJson(p.statistics.paired[0], "linearised");
    }
    points.push_back(std::move(q));
  }
  j["points"] = std::move(points);
  if (config.crosscheck) {
    const rl::TrainOptions& t = config.train_linearised.learner.train;
    formats::Json& c = j["crosscheck"];
    c["iterations"] = t.iterations;
    c["episodes"] = r.trained_linearised.episodes;
    c["horizon"] = r.trained_linearised.horizon;
    c["train_amplitudes"] = formats::JsonArray(std::vector<double>{t.initial_scale_min * config.sigma_ref,
                                                                   t.initial_scale_max * config.sigma_ref});
    c["final_mean_cost"]["linearised"] =
        JsonValue(r.trained_linearised.history.empty() ? NAN : r.trained_linearised.history.back().mean_cost);
    c["final_mean_cost"]["nonlinear"] =
        JsonValue(r.trained_nonlinear.history.empty() ? NAN : r.trained_nonlinear.history.back().mean_cost);
    formats::Json rows = formats::Json::array();
    for (const CrossCheckRow& row : r.rows) {
      formats::Json x = CostJson(row.statistics);
      x["amplitude"] = JsonValue(row.amplitude);
      x["policy"] = row.policy;
      x["left_region"] = JsonValue(row.left);
      x["paired"] = PairedJson(row.to_heuristic_paired, "control-aware");
      x["gap_to_trained_nonlinear"] = JsonValue(row.to_trained_nonlinear.gap);
      x["gap_to_trained_nonlinear_se"] = JsonValue(row.to_trained_nonlinear.std_error);
      rows.push_back(std::move(x));
    }
    c["rows"] = std::move(rows);
  }
  j["resolved_scenario"] = formats::ResolvedScenarioYaml(system.spec());
  return j.dump(1) + "\n";
}

void WriteLinearisationStudy(const std::string& dir, const LinearisationStudyConfig& config, LinearisationStudyResult* r) {
  const rl::System& system = *config.system;
  formats::EnsureDirectory(dir);
  formats::WriteFileAtomic(dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  formats::WriteFileAtomic(dir + "/study.csv", StudyCsv(r->points));
  if (config.crosscheck) {
    formats::WriteFileAtomic(dir + "/crosscheck.csv", CrossCheckCsv(r->rows));
    WriteTrainOutputs(dir + "/train-linearised", config.train_linearised, r->trained_linearised);
    WriteTrainOutputs(dir + "/train-nonlinear", config.train_nonlinear, r->trained_nonlinear);
  }
  formats::WriteFileAtomic(dir + "/fig-linearisation.csv", StudyFigureData(r->points));
  formats::WriteFileAtomic(dir + "/summary.json", LinearisationStudyJson(config, *r));
  r->figure = false;
  if (GnuplotAvailable()) {
    RunGnuplot(dir, "fig-linearisation",
               StudyFigureScript(r->points, system.spec().name + ": nonlinear vs linearised closed loops, policy " +
                                                config.policy_label + ", allocation " + ToString(config.options.allocation)));
    r->figure = true;
  }
}

std::string LinearisationStudyReport(const std::string& dir, const LinearisationStudyConfig& config,
                                     const LinearisationStudyResult& r) {
  const rl::System& system = *config.system;
  const StudyOptions& so = config.options;
  std::string out;
  out += Printf("scenario %s: %d plants, %d episodes x %d steps per point, seed %llu, policy %s, allocation %s\n",
                system.spec().name.c_str(), system.m(), so.episodes, so.horizon, static_cast<unsigned long long>(so.seed),
                config.policy_label.c_str(), ToString(so.allocation));
  out += Printf("x0 = x* + (a / %g) L z (largest initial std = a); validity region: %s\n", config.sigma_ref,
                config.region.empty() ? "none" : config.region.text.c_str());
  const rl::StatisticsOptions st = StudyStatisticsOptions(so);
  const std::string level = Printf("%.0f%%", 100 * st.level);
  std::vector<std::vector<std::string>> table = {
      {"amplitude", "noise", "rms error", "max error", "J nonlinear", level + " CI", "median", "q90", "q99", "J linearised",
       level + " CI", "median", "q90", "q99", "J nl / J lin", level + " CI", "nl wins", "left nl", "left lin"}};
  for (const StudyPoint& p : r.points) {
    const bool have = p.statistics.policies.size() == 2;
    const rl::CostStatistics nl = have ? p.statistics.policies[0] : rl::CostStatistics{};
    const rl::CostStatistics lin = have ? p.statistics.policies[1] : rl::CostStatistics{};
    const rl::PairedStatistics ps = have ? p.statistics.paired[0] : rl::PairedStatistics{};
    table.push_back({Printf("%.4g", p.amplitude), Printf("%.3g", p.noise_scale), Printf("%.3e", p.rms_error),
                     Printf("%.3e", p.max_error), Printf("%.5g", p.cost_nonlinear.mean), IntervalText(nl.mean_ci),
                     Printf("%.5g", nl.summary.median), Printf("%.5g", nl.quantile_90), Printf("%.5g", nl.quantile_99),
                     Printf("%.5g", p.cost_linearised.mean), IntervalText(lin.mean_ci), Printf("%.5g", lin.summary.median),
                     Printf("%.5g", lin.quantile_90), Printf("%.5g", lin.quantile_99), Printf("%.4f", ps.ratio),
                     Printf("[%.4f, %.4f]", ps.ratio_ci.lower, ps.ratio_ci.upper), Printf("%.3f", ps.win_rate),
                     Printf("%.3f", p.left_nonlinear), Printf("%.3f", p.left_linearised)});
  }
  out += Table(table);
  out += Printf("%s intervals: %s, %d resamples of the episodes; J nl / J lin paired on common random numbers; nl wins: "
                "fraction of episodes where the nonlinear loop costs less\n",
                level.c_str(), rl::ToString(st.method), st.resamples);
  for (double s : so.noise_scales) out += OrderLine(r.points, s);
  if (config.crosscheck) {
    out += Printf("cross-check on the nonlinear plant (trained %d iterations x %d episodes x %d steps on each model):\n",
                  config.train_linearised.learner.train.iterations, r.trained_linearised.episodes, r.trained_linearised.horizon);
    std::vector<std::vector<std::string>> rows = {{"amplitude", "policy", "mean cost", level + " CI", "median", "q90", "q99",
                                                   "/control-aware", level + " CI", "wins vs control-aware",
                                                   "gap to trained-nonlin. (se)", "left"}};
    for (const CrossCheckRow& c : r.rows)
      rows.push_back({Printf("%.4g", c.amplitude), c.policy, Printf("%.5g", c.summary.mean), IntervalText(c.statistics.mean_ci),
                      Printf("%.5g", c.summary.median), Printf("%.5g", c.statistics.quantile_90),
                      Printf("%.5g", c.statistics.quantile_99), Printf("%.4f", c.to_heuristic_paired.ratio),
                      Printf("[%.4f, %.4f]", c.to_heuristic_paired.ratio_ci.lower, c.to_heuristic_paired.ratio_ci.upper),
                      Printf("%.3f", c.to_heuristic_paired.win_rate),
                      Printf("%+.3f (%.3f)", c.to_trained_nonlinear.gap, c.to_trained_nonlinear.std_error), Printf("%.3f", c.left)});
    out += Table(rows, 2);
  }
  out += "results written to " + dir + (r.figure ? " (figure fig-linearisation.png)" : "") + "\n";
  return out;
}

void WriteLinearisationReport(const std::string& dir, const std::string& shown_dir, const LinearisationStudyConfig& config,
                              const LinearisationStudyResult& result, const std::string& command_line,
                              const std::vector<double>& seconds) {
  const rl::System& system = *config.system;
  const StudyOptions& so = config.options;
  ReportPage page;
  page.title = "wcs linearisation-study: " + system.spec().name;
  page.command_line = command_line;
  std::string amplitudes, scales;
  for (double a : so.amplitudes) amplitudes += (amplitudes.empty() ? "" : ",") + formats::FormatDouble(a);
  for (double s : so.noise_scales) scales += (scales.empty() ? "" : ",") + formats::FormatDouble(s);
  page.details = {
      {"scenario", system.spec().name + " (hash " + formats::ScenarioHash(system.spec()) + "), " + std::to_string(system.m()) + " plants"},
      {"seed", std::to_string(so.seed)},
      {"points", std::to_string(so.amplitudes.size()) + " amplitudes (" + amplitudes + ") x " + std::to_string(so.noise_scales.size()) +
                     " noise scales (" + scales + ")"},
      {"episodes x steps", std::to_string(so.episodes) + " x " + std::to_string(so.horizon) + " per point"},
      {"policy", config.policy_label + ", allocation " + ToString(so.allocation)}};
  std::string when;
  if (!seconds.empty()) when = Printf("%.2f s (study, %d threads)", seconds[0], so.threads);
  if (seconds.size() > 1) when += Printf(", %.2f s (cross-check)", seconds[1]);
  page.details.emplace_back("time", when);
  const std::string text = LinearisationStudyReport(shown_dir, config, result);
  const std::size_t cut = config.crosscheck ? text.find("cross-check on the nonlinear plant") : std::string::npos;
  page.tables.push_back({"study", "Nonlinear against linearised loop", text.substr(0, cut)});
  if (cut != std::string::npos) page.tables.push_back({"crosscheck", "Learning cross-check", text.substr(cut)});
  page.figures = {"fig-linearisation.png"};
  page.inputs.push_back({"scenario", "Resolved scenario", formats::ResolvedScenarioYaml(system.spec())});
  WriteReportPage(dir, page);
}

}  // namespace wcs::studies

#include "wcs/studies/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "wcs/common/random.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/studies/figures.h"
#include "wcs/version.h"

namespace wcs::studies {

const std::vector<std::string> kReportFiles = {"report.html", "fig-costs.csv", "fig-paired.csv", "fig-plants.csv"};

namespace {

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string Html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const unsigned a = static_cast<unsigned char>(in[i]);
    const unsigned b = i + 1 < in.size() ? static_cast<unsigned char>(in[i + 1]) : 0u;
    const unsigned c = i + 2 < in.size() ? static_cast<unsigned char>(in[i + 2]) : 0u;
    const unsigned v = (a << 16) | (b << 8) | c;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? t[v & 63] : '=';
  }
  return out;
}

std::string ReadBinary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Sorted finite costs of policy k.
std::vector<double> SortedFinite(const rl::PolicyEvaluation& pe) {
  std::vector<double> v;
  for (Eigen::Index e = 0; e < pe.result.cost.size(); ++e)
    if (!pe.result.diverged[e] && std::isfinite(pe.result.cost[e]) && pe.result.cost[e] > 0) v.push_back(pe.result.cost[e]);
  std::sort(v.begin(), v.end());
  return v;
}

const char* kHead =
    "set terminal pngcairo size 1000,600 noenhanced font 'Sans,11'\n"
    "set datafile separator ','\nset datafile missing ''\nset grid\n";

std::string LogAxis(const char* axis, double lo, double hi) { return LogAxisCommands(axis, lo, hi); }

// fig-trajectory-E.csv and its script: one column of panels per policy (state deviation of the
// first state component, power, fading), rows sharing their y range, plant i in SeriesStyle(i),
// the key once on the right. At most kTrajectoryPlants plants, evenly spaced over the scenario's
// order when it has more (gnuplot reads the data file once per curve: 1000 plants took minutes).
constexpr int kTrajectoryPlants = 12;

std::string TrajectoryFigure(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                             const EpisodeTrajectories& et, const std::string& stem) {
  const std::size_t P = ev.policies.size();
  std::vector<int> shown;  // the plants drawn, in scenario order
  if (system.m() <= kTrajectoryPlants) {
    for (int i = 0; i < system.m(); ++i) shown.push_back(i);
  } else {
    for (int j = 0; j < kTrajectoryPlants; ++j)
      shown.push_back(static_cast<int>(std::lround(static_cast<double>(j) * (system.m() - 1) / (kTrajectoryPlants - 1))));
  }
  const int m = static_cast<int>(shown.size());
  const int T = static_cast<int>(et.trajectories.front().p.cols());
  const double Ts = system.spec().sample_period;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  auto see = [&](int row, double v) {
    if (!std::isfinite(v)) return;
    lo[row] = std::min(lo[row], v);
    hi[row] = std::max(hi[row], v);
  };
  std::ostringstream data;
  data << "time";
  for (std::size_t k = 0; k < P; ++k)
    for (int i = 0; i < m; ++i) data << "," << ev.policies[k].name << "." << system.plants()[shown[i]].name << ".dx";
  for (std::size_t k = 0; k < P; ++k)
    for (int i = 0; i < m; ++i) data << "," << ev.policies[k].name << "." << system.plants()[shown[i]].name << ".p";
  for (int i = 0; i < m; ++i) data << "," << system.plants()[shown[i]].name << ".h";
  data << "\n";
  for (int t = 0; t <= T; ++t) {
    data << formats::FormatDouble(t * Ts);
    for (std::size_t k = 0; k < P; ++k)
      for (int i = 0; i < m; ++i) {
        const rl::PlantModel& pm = system.plants()[shown[i]];
        const double v = et.trajectories[k].x(pm.offset, t) - pm.x_op[0];
        see(0, v);
        data << "," << formats::FormatDouble(v);
      }
    for (std::size_t k = 0; k < P; ++k)
      for (int i = 0; i < m; ++i) {
        const double v = t < T ? et.trajectories[k].p(shown[i], t) : et.trajectories[k].p(shown[i], T - 1);  // the last step held
        see(1, v);
        data << "," << formats::FormatDouble(v);
      }
    for (int i = 0; i < m; ++i) {
      const double v = t < T ? et.trajectories[0].h(shown[i], t) : et.trajectories[0].h(shown[i], T - 1);
      see(2, v);
      data << "," << formats::FormatDouble(v);
    }
    data << "\n";
  }
  formats::WriteFileAtomic(dir + "/" + stem + ".csv", data.str());
  auto range = [&](int row) {
    double a = lo[row], b = hi[row];
    if (!(a <= b)) a = -1, b = 1;
    if (row > 0) a = std::min(a, 0.0);
    const double pad = b > a ? 0.05 * (b - a) : std::max(1e-3, 0.05 * std::abs(a));
    return "[" + formats::FormatDouble(a - pad) + ":" + formats::FormatDouble(b + pad) + "]";
  };
  const std::vector<std::string> colours = PolicyColours([&] {
    std::vector<std::string> n;
    for (const auto& pe : ev.policies) n.push_back(pe.name);
    return n;
  }());
  std::ostringstream os;
  const int width = static_cast<int>(std::max<std::size_t>(1000, 330 * P + 260));
  const double key_left = 1.0 - 200.0 / width;  // 200 px for the key of the plants
  std::string costs;
  const std::string which = m < system.m() ? ", " + std::to_string(m) + " of the " + std::to_string(system.m()) +
                                                  " plants (evenly spaced)"
                                            : std::string();
  os << "set terminal pngcairo size " << width << ",900 noenhanced font 'Sans,10'\nset datafile separator ','\nset grid\n"
     << "set output '" << stem << ".png'\n"
     << "set multiplot title " << Quote("test episode " + std::to_string(et.chosen.episode) + " (" + et.chosen.label +
                                      "), every policy on the same random draws" + which) << "\n";
  const char* ylabels[3] = {"state x - x* (first component)", "power p", "fading h"};
  for (int row = 0; row < 3; ++row)
    for (std::size_t k = 0; k < P; ++k) {
      os << PanelMargins(row, static_cast<int>(k), 3, static_cast<int>(P), 0.07, key_left - 0.01, 0.07, 0.9, 0.03, 0.05);
      os << "set yrange " << range(row) << "\nset xrange [0:" << formats::FormatDouble(T * Ts) << "]\n";
      os << (row == 2 ? "set xlabel 'time (s)'\nset format x '%g'\n" : "unset xlabel\nset format x ''\n");
      os << (k == 0 ? std::string("set ylabel ") + Quote(ylabels[row]) + "\nset format y '%g'\n" : "unset ylabel\nset format y ''\n");
      if (row == 0) {
        const rl::SimulationResult& r = ev.policies[k].result;
        char cost[32];
        std::snprintf(cost, sizeof cost, "cost %.4g", r.cost[et.chosen.episode]);
        const std::string c = r.diverged[et.chosen.episode] ? std::string("diverged") : std::string(cost);
        os << "set title " << Quote(ev.policies[k].name + " (" + c + ")") << " textcolor rgb '" << colours[k] << "'\n";
      } else {
        os << "unset title\n";
      }
      // The key once: plant names, right of the first row.
      if (row == 0 && k == 0) os << "set key at screen " << formats::FormatDouble(key_left + 0.01) << ",0.9 left top Left reverse samplen 2\n";
      else os << "unset key\n";
      os << "plot ";
      for (int i = 0; i < m; ++i) {
        const int col = row == 0 ? 2 + static_cast<int>(k) * m + i
                        : row == 1 ? 2 + static_cast<int>(P) * m + static_cast<int>(k) * m + i
                                   : 2 + 2 * static_cast<int>(P) * m + i;
        os << (i ? ", \\\n     " : "") << "'" << stem << ".csv' every ::1 using 1:" << col << " with "
           << (row == 0 ? "lines" : "steps") << " lw 1.5 " << SeriesStyle(static_cast<std::size_t>(i)) << " title "
           << Quote(system.plants()[shown[i]].name);
      }
      os << "\n";
    }
  os << "unset multiplot\n";
  return os.str();
}

}  // namespace

std::vector<std::string> WriteRunReport(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                                        const RunInfo& info, bool figures, const std::vector<EpisodeTrajectories>& episodes,
                                        const ReportExtras& extras) {
  formats::EnsureDirectory(dir);
  const std::size_t P = ev.policies.size();
  std::vector<std::string> names;
  for (const auto& pe : ev.policies) names.push_back(pe.name);
  const std::vector<std::string> colour = PolicyColours(names);
  auto PolicyColour = [&](std::size_t k) { return colour[k]; };
  // fig-costs.csv: 1000 quantiles of each policy's finite episode costs (the ECDF).
  constexpr int kPoints = 1000;
  double cmin = INFINITY, cmax = 0;
  {
    std::vector<std::vector<double>> sorted;
    for (const auto& pe : ev.policies) {
      sorted.push_back(SortedFinite(pe));
      if (!sorted.back().empty()) {
        cmin = std::min(cmin, sorted.back().front());
        cmax = std::max(cmax, sorted.back().back());
      }
    }
    std::ostringstream os;
    os << "fraction";
    for (const auto& pe : ev.policies) os << "," << pe.name;
    os << "\n";
    for (int i = 0; i < kPoints; ++i) {
      const double q = (i + 0.5) / kPoints;
      os << formats::FormatDouble(q);
      for (const auto& s : sorted) os << "," << (s.empty() ? "" : formats::FormatDouble(rl::SortedQuantile(s, q)));
      os << "\n";
    }
    formats::WriteFileAtomic(dir + "/fig-costs.csv", os.str());
  }
  // fig-paired.csv: ratio of means to the reference with its interval.
  double rmin = INFINITY, rmax = 0;
  {
    std::ostringstream os;
    os << "index,policy,ratio,lower,upper,colour\n";
    for (std::size_t k = 0; k < P; ++k) {
      const rl::PairedStatistics& ps = ev.statistics.paired[k];
      for (double v : {ps.ratio, ps.ratio_ci.lower, ps.ratio_ci.upper})
        if (v > 0 && std::isfinite(v)) {
          rmin = std::min(rmin, v);
          rmax = std::max(rmax, v);
        }
      os << k << "," << ev.policies[k].name << "," << formats::FormatDouble(ps.ratio) << ","
         << formats::FormatDouble(ps.ratio_ci.lower) << "," << formats::FormatDouble(ps.ratio_ci.upper) << ","
         << std::stoul(PolicyColour(k).substr(1), nullptr, 16) << "\n";
    }
    formats::WriteFileAtomic(dir + "/fig-paired.csv", os.str());
  }
  // fig-plants.csv: per plant, every policy's mean cost and delivered share.
  const bool per_plant = std::all_of(ev.policies.begin(), ev.policies.end(), [](const auto& pe) { return pe.result.plants.has_value(); });
  double pmin = INFINITY, pmax = 0;
  if (per_plant) {
    std::ostringstream os;
    os << "index,plant";
    for (const auto& pe : ev.policies) os << "," << pe.name << ".cost";
    for (const auto& pe : ev.policies) os << "," << pe.name << ".delivered";
    os << "\n";
    for (int i = 0; i < system.m(); ++i) {
      os << i << "," << system.plants()[i].name;
      for (const auto& pe : ev.policies) {
        const double c = pe.result.plants->cost[i];
        if (c > 0 && std::isfinite(c)) {
          pmin = std::min(pmin, c);
          pmax = std::max(pmax, c);
        }
        os << "," << formats::FormatDouble(c);
      }
      for (const auto& pe : ev.policies) os << "," << formats::FormatDouble(pe.result.plants->delivered[i]);
      os << "\n";
    }
    formats::WriteFileAtomic(dir + "/fig-plants.csv", os.str());
  }

  std::vector<std::string> drawn;
  // A figure that gnuplot cannot draw is reported on stderr and left out of the report; the run's
  // results are written already.
  // The figures are drawn by one gnuplot, after the last is added (GnuplotBatch).
  GnuplotBatch batch(dir);
  auto draw = [&](const std::string& name, const std::string& script) {
    try {
      batch.Add(name, script);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s\n", e.what());
    }
  };
  if (figures && GnuplotAvailable()) {
    const std::string ref = ev.reference();
    if (cmax > 0) {
      std::ostringstream os;
      os << kHead << "set output 'fig-cost-distribution.png'\n"
         << "set title 'test cost per episode: empirical distribution (" << ev.options.episodes << " episodes)'\n"
         << "set xlabel 'test cost (log scale)'\nset ylabel 'fraction of episodes with cost <= x'\nset key bottom right\n"
         << "set yrange [0:1]\n" << LogAxis("x", cmin, cmax) << "plot ";
      for (std::size_t k = 0; k < P; ++k)
        os << (k ? ", \\\n     " : "") << "'fig-costs.csv' every ::1 using " << k + 2 << ":1 with lines lw 2 lc rgb '"
           << PolicyColour(k) << "' title " << Quote(ev.policies[k].name);
      os << "\n";
      draw("fig-cost-distribution", os.str());
    }
    if (rmax > 0) {
      std::ostringstream os;
      os << kHead << "set output 'fig-paired-ratio.png'\nunset key\n"
         << "set title " << Quote("ratio of mean cost to " + ref + " on common random numbers, " +
                                  formats::FormatDouble(100 * ev.statistics.options.level) + "% " +
                                  rl::ToString(ev.statistics.options.method) + " interval")
         << "\nset ylabel " << Quote("mean cost / mean cost of " + ref) << "\n"
         << "set xrange [-0.5:" << P - 0.5 << "]\n" << LogAxis("y", rmin / 1.2, rmax * 1.2)
         << "set yrange [" << formats::FormatDouble(rmin / 1.2) << ":" << formats::FormatDouble(rmax * 1.2) << "]\n"
         << "plot 1 with lines dt 2 lc rgb '#555555', \\\n"
         << "     'fig-paired.csv' every ::1 using 1:3:4:5:6:xtic(2) with yerrorbars pt 7 ps 1.5 lw 2 lc rgb variable\n";
      draw("fig-paired-ratio", os.str());
    }
    if (per_plant && pmax > 0) {
      std::ostringstream os;
      // Both panels share the margins, so their plant axes line up; the key is drawn once, on top.
      os << "set terminal pngcairo size 1000,760 noenhanced font 'Sans,11'\nset datafile separator ','\nset grid\n"
         << "set output 'fig-per-plant.png'\nset multiplot title 'per-plant breakdown'\n"
         << PanelMargins(0, 0, 2, 1, 0.1, 0.97, 0.1, 0.87, 0.0, 0.12)
         << "set xrange [-0.5:" << system.m() - 0.5 << "]\nset xtics rotate by -30\n"
         << "set key at screen 0.5,0.93 center center horizontal\n"
         << "set ylabel 'mean cost of the plant'\n" << LogAxis("y", pmin / 1.3, pmax * 1.3) << "set yrange ["
         << formats::FormatDouble(pmin / 1.3) << ":" << formats::FormatDouble(pmax * 1.3) << "]\nplot ";
      for (std::size_t k = 0; k < P; ++k)
        os << (k ? ", \\\n     " : "") << "'fig-plants.csv' every ::1 using 1:" << k + 3 << (k ? "" : ":xtic(2)")
           << " with linespoints pt 7 lw 2 lc rgb '" << PolicyColour(k) << "' title " << Quote(ev.policies[k].name);
      os << "\n" << PanelMargins(1, 0, 2, 1, 0.1, 0.97, 0.1, 0.87, 0.0, 0.12)
         << "unset logscale y\nset format y '%g'\nset ytics auto\nunset key\nset yrange [0:1]\n"
         << "set ylabel 'share of packets delivered'\nplot ";
      for (std::size_t k = 0; k < P; ++k)
        os << (k ? ", \\\n     " : "") << "'fig-plants.csv' every ::1 using 1:" << P + k + 3 << (k ? "" : ":xtic(2)")
           << " with linespoints pt 7 lw 2 lc rgb '" << PolicyColour(k) << "' notitle";
      os << "\nunset multiplot\n";
      draw("fig-per-plant", os.str());
    }
  }
  // The trajectories of the chosen episodes: data always, figures when drawn.
  for (const EpisodeTrajectories& et : episodes) {
    if (et.trajectories.empty()) continue;
    const std::string stem = "fig-trajectory-" + std::to_string(et.chosen.episode);
    const std::string script = TrajectoryFigure(dir, system, ev, et, stem);
    if (figures && GnuplotAvailable()) draw(stem, script);
  }
  try {
    drawn = batch.Draw();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: %s\n", e.what());
  }

  // report.html
  std::ostringstream h;
  char when[64];
  std::snprintf(when, sizeof when, "%.2f s", info.seconds);
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>wcs " << Html(info.command) << ": "
    << Html(system.spec().name) << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:2em;max-width:1200px}pre{background:#f6f6f6;padding:.6em;overflow-x:auto}"
    << "table.meta td{padding:.1em 1em .1em 0}img{max-width:100%;border:1px solid #ddd;margin:.5em 0}"
    << ".swatch{display:inline-block;width:1em;height:1em;margin-right:.3em;vertical-align:middle}\n"
    << "</style></head><body>\n<h1>wcs " << Html(info.command) << ": " << Html(system.spec().name) << "</h1>\n"
    << "<table class=\"meta\" id=\"run\">\n"
    << "<tr><td>command line</td><td><code>" << Html(info.command_line) << "</code></td></tr>\n"
    << "<tr><td>wcs version</td><td>" << Html(WCS_VERSION) << "</td></tr>\n"
    << "<tr><td>scenario</td><td>" << Html(system.spec().name) << " (hash " << Html(formats::ScenarioHash(system.spec()))
    << "), " << system.m() << " plants</td></tr>\n"
    << "<tr><td>seed</td><td>" << ev.options.seed << "</td></tr>\n"
    << "<tr><td>episodes x steps</td><td>" << ev.options.episodes << " x " << ev.options.horizon << "</td></tr>\n"
    << "<tr><td>time</td><td>" << when << " (evaluation, " << ev.options.threads << " threads)</td></tr>\n";
  for (const auto& [label, text] : extras.details) h << "<tr><td>" << Html(label) << "</td><td>" << Html(text) << "</td></tr>\n";
  h
    << "<tr><td>policies</td><td>";
  for (std::size_t k = 0; k < P; ++k)
    h << "<span class=\"swatch\" style=\"background:" << PolicyColour(k) << "\"></span>" << Html(ev.policies[k].name) << " ";
  h << "</td></tr>\n</table>\n"
    << "<h2>Statistics</h2>\n<pre id=\"statistics\">" << Html(formats::SimulationTable(system, ev)) << "</pre>\n";
  if (per_plant) h << "<h2>Per plant</h2>\n<pre id=\"per-plant\">" << Html(formats::PlantBreakdownTable(ev)) << "</pre>\n";
  if (!episodes.empty()) {
    h << "<h2>Trajectories</h2>\n<table class=\"meta\" id=\"trajectories\">\n<tr><td>episode</td><td>chosen as</td>";
    for (std::size_t k = 0; k < P; ++k) h << "<td>" << Html(ev.policies[k].name) << "</td>";
    h << "</tr>\n";
    for (const EpisodeTrajectories& et : episodes) {
      h << "<tr><td>" << et.chosen.episode << "</td><td>" << Html(et.chosen.label) << "</td>";
      for (std::size_t k = 0; k < P; ++k) {
        const rl::SimulationResult& r = ev.policies[k].result;
        h << "<td>" << (r.diverged[et.chosen.episode] ? std::string("diverged") : formats::FormatDouble(r.cost[et.chosen.episode]))
          << "</td>";
      }
      h << "</tr>\n";
    }
    h << "</table>\n";
  }
  std::vector<std::string> embedded = drawn;
  embedded.insert(embedded.end(), extras.figures.begin(), extras.figures.end());
  if (!embedded.empty()) h << "<h2>Figures</h2>\n";
  for (const std::string& f : embedded)
    h << "<figure id=\"" << Html(f.substr(0, f.size() - 4)) << "\"><img alt=\"" << Html(f)
      << "\" src=\"data:image/png;base64," << Base64(ReadBinary(dir + "/" + f)) << "\"></figure>\n";
  h << "<h2>Resolved scenario</h2>\n<pre id=\"scenario\">" << Html(formats::ResolvedScenarioYaml(system.spec()))
    << "</pre>\n</body></html>\n";
  formats::WriteFileAtomic(dir + "/report.html", h.str());
  return drawn;
}

std::vector<std::string> WriteTrainReport(const std::string& dir, const TrainJob& job, const TrainResult& result,
                                          const RunInfo& info, bool figures) {
  formats::EnsureDirectory(dir);
  const rl::System& system = *result.system;
  // The trained and the built-in policies on the measure of the training cost: the discounted
  // cost over the training horizon, initial states scaled as the learner scales them, no
  // exploration; episodes of the scenario's seed, the same for every policy.
  const rl::TrainOptions& to = job.learner.train;
  // Without figures nothing is evaluated (the report then has no table of the policies).
  const int N = figures ? std::min(system.spec().test_episodes, 500) : 0;
  const int T = result.horizon > 0 ? result.horizon : system.spec().test_horizon;
  const std::uint64_t seed = system.spec().seed;
  std::vector<std::unique_ptr<policy::AllocationPolicy>> made;
  std::vector<const policy::AllocationPolicy*> all = {result.policy.get()};
  std::vector<std::string> names = {result.policy->name()};
  for (const std::string& name : rl::DefaultPolicyNames(system)) {
    made.push_back(rl::PolicyRegistry::Global().Make(name, system));
    all.push_back(made.back().get());
    names.push_back(name);
  }
  const std::vector<std::string> colour = PolicyColours(names);
  struct Line {
    double mean = 0, lower = 0, upper = 0;
    int used = 0, diverged = 0;
  };
  std::vector<Line> lines(all.size());
  if (N > 0) {
    constexpr int kChunk = 250;
    std::vector<double> sum(all.size(), 0.0), sum2(all.size(), 0.0);
    rl::Environment env(system, std::min(kChunk, N));
    Eigen::MatrixXd p(system.m(), std::min(kChunk, N));
    for (int first = 0; first < N; first += kChunk) {
      const int n = std::min(kChunk, N - first);
      Eigen::VectorXd scales = Eigen::VectorXd::Ones(n);
      if (to.initial_scale_max > to.initial_scale_min)
        for (int e = 0; e < n; ++e) {
          random::RandomStream rs(seed, random::Purpose::kTraining, static_cast<std::uint64_t>(first + e), 1);
          scales[e] = std::exp(std::log(to.initial_scale_min) +
                               (std::log(to.initial_scale_max) - std::log(to.initial_scale_min)) * rs.Uniform());
        }
      for (std::size_t k = 0; k < all.size(); ++k) {
        env.Reset(seed, static_cast<std::uint64_t>(first), n, &scales);
        Eigen::VectorXd disc = Eigen::VectorXd::Zero(n);
        double discount = 1.0;
        for (int t = 0; t < T; ++t) {
          env.Observe();
          auto pb = p.leftCols(n);
          all[k]->Allocate(env.observation(), pb);
          env.Step(pb);
          disc += discount * env.stage_cost();
          discount *= system.spec().discount;
        }
        for (int e = 0; e < n; ++e) {
          if (env.diverged(e) || !std::isfinite(disc[e])) {
            ++lines[k].diverged;
            continue;
          }
          sum[k] += disc[e];
          sum2[k] += disc[e] * disc[e];
          ++lines[k].used;
        }
      }
    }
    for (std::size_t k = 0; k < all.size(); ++k) {
      Line& l = lines[k];
      if (l.used == 0) continue;
      l.mean = sum[k] / l.used;
      const double var = l.used > 1 ? std::max(0.0, (sum2[k] - l.used * l.mean * l.mean) / (l.used - 1)) : 0.0;
      const double half = 1.959963984540054 * std::sqrt(var / l.used);
      l.lower = l.mean - half;
      l.upper = l.mean + half;
    }
  }
  std::ostringstream base;
  base << "policy,mean,lower,upper,episodes,diverged\n";
  double lo = INFINITY, hi = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Line& l = lines[k];
    if (l.used > 0 && l.mean > 0) lo = std::min(lo, l.mean), hi = std::max(hi, l.mean);
    base << names[k] << "," << formats::FormatDouble(l.mean) << "," << formats::FormatDouble(l.lower) << ","
         << formats::FormatDouble(l.upper) << "," << l.used << "," << l.diverged << "\n";
  }
  if (figures) formats::WriteFileAtomic(dir + "/fig-baselines.csv", base.str());
  const int n = static_cast<int>(result.history.size());
  const int window = std::max(1, n / 20);
  {
    std::ostringstream os;
    os << "iteration,mean_cost,moving_average\n";
    double run = 0;
    for (int k = 0; k < n; ++k) {
      const double c = result.history[k].mean_cost;
      run += c;
      if (k >= window) run -= result.history[k - window].mean_cost;
      const int w = std::min(k + 1, window);
      if (c > 0 && std::isfinite(c)) lo = std::min(lo, c), hi = std::max(hi, c);
      os << result.history[k].iteration << "," << formats::FormatDouble(c) << "," << formats::FormatDouble(run / w) << "\n";
    }
    formats::WriteFileAtomic(dir + "/fig-training.csv", os.str());
  }
  std::vector<std::string> drawn;
  if (figures && n > 0 && hi > 0 && GnuplotAvailable()) {
    std::ostringstream os;
    os << "set terminal pngcairo size 1000,640 noenhanced font 'Sans,11'\nset datafile separator ','\nset grid\n"
       << "set output 'fig-learning-curve.png'\n"
       << "set title " << Quote("learning curve: " + system.spec().name + " (" + std::to_string(result.episodes) +
                                " episodes x " + std::to_string(T) + " steps per iteration)")
       << "\nset xlabel 'iteration'\nset ylabel 'discounted training cost (mean over episodes)'\n"
       << "set key below horizontal maxcols 3\nset xrange [0:" << std::max(1, n - 1) << "]\n"
       << LogAxisCommands("y", lo / 1.1, hi * 1.1) << "set yrange [" << formats::FormatDouble(lo / 1.1) << ":"
       << formats::FormatDouble(hi * 1.1) << "]\n"
       << "plot 'fig-training.csv' every ::1 using 1:2 with lines lc rgb '#b0b0b0' title 'batch mean', \\\n"
       << "     '' every ::1 using 1:3 with lines lw 2 lc rgb '" << colour[0] << "' title 'moving average (" << window << ")'";
    for (std::size_t k = 0; k < all.size(); ++k)
      if (lines[k].used > 0 && lines[k].mean > 0) {
        char v[32];
        std::snprintf(v, sizeof v, " %.4g", lines[k].mean);
        os << ", \\\n     " << formats::FormatDouble(lines[k].mean) << " with lines lw 2 dt " << (k == 0 ? 1 : 2) << " lc rgb '"
           << colour[k] << "' title " << Quote(names[k] + (k == 0 ? " (trained, no exploration)" : "") + v);
      }
    os << "\n";
    try {
      if (RunGnuplot(dir, "fig-learning-curve", os.str())) drawn.push_back("fig-learning-curve.png");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s\n", e.what());
    }
  }
  // report.html
  long long diverged = 0, skipped = 0;
  for (const auto& s : result.history) diverged += s.diverged, skipped += s.skipped;
  char when[64];
  std::snprintf(when, sizeof when, "%.2f s", info.seconds);
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>wcs train: " << Html(system.spec().name)
    << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:2em;max-width:1200px}pre{background:#f6f6f6;padding:.6em;overflow-x:auto}"
    << "table.meta td{padding:.1em 1em .1em 0}img{max-width:100%;border:1px solid #ddd;margin:.5em 0}"
    << "table.stats{border-collapse:collapse}table.stats td,table.stats th{padding:.2em .8em;border-bottom:1px solid #ddd;text-align:right}"
    << ".swatch{display:inline-block;width:1em;height:1em;margin-right:.3em;vertical-align:middle}\n"
    << "</style></head><body>\n<h1>wcs train: " << Html(system.spec().name) << "</h1>\n"
    << "<table class=\"meta\" id=\"run\">\n"
    << "<tr><td>command line</td><td><code>" << Html(info.command_line) << "</code></td></tr>\n"
    << "<tr><td>wcs version</td><td>" << Html(WCS_VERSION) << "</td></tr>\n"
    << "<tr><td>scenario</td><td>" << Html(system.spec().name) << " (hash " << Html(formats::ScenarioHash(system.spec()))
    << "), " << system.m() << " plants</td></tr>\n"
    << "<tr><td>seed</td><td>" << job.learner.train.seed << "</td></tr>\n"
    << "<tr><td>iterations x episodes x steps</td><td>" << n << " x " << result.episodes << " x " << result.horizon << "</td></tr>\n"
    << "<tr><td>time</td><td>" << when << " (training, " << job.learner.train.threads << " threads)</td></tr>\n"
    << "<tr><td>pre-training</td><td>" << result.pretrain.iterations << " iterations, cross-entropy "
    << formats::FormatDouble(result.pretrain.initial_loss) << " to " << formats::FormatDouble(result.pretrain.final_loss) << "</td></tr>\n"
    << "<tr><td>final batch mean</td><td>" << (n ? formats::FormatDouble(result.history.back().mean_cost) : std::string("-"))
    << "</td></tr>\n"
    << "<tr><td>diverged episodes, skipped updates</td><td>" << diverged << ", " << skipped << "</td></tr>\n</table>\n"
    ;
  if (figures) {
  h << "<h2>Trained and built-in policies</h2>\n<p>Mean discounted cost over " << T << " steps (the training cost, initial "
    << "states scaled as in training by exp(U(log " << formats::FormatDouble(to.initial_scale_min) << ", log "
    << formats::FormatDouble(to.initial_scale_max) << ")), no exploration), " << N << " episodes of seed " << seed
    << " on common random numbers, 95% normal interval. The learning curve's batch mean also carries the exploration "
    << "noise of training.</p>\n"
    << "<table class=\"stats\" id=\"statistics\">\n<tr><th>policy</th><th>mean</th><th>95% interval</th><th>episodes</th><th>diverged</th></tr>\n";
  for (std::size_t k = 0; k < all.size(); ++k)
    h << "<tr><td style=\"text-align:left\"><span class=\"swatch\" style=\"background:" << colour[k] << "\"></span>"
      << Html(names[k]) << "</td><td>" << formats::FormatDouble(lines[k].mean) << "</td><td>["
      << formats::FormatDouble(lines[k].lower) << ", " << formats::FormatDouble(lines[k].upper) << "]</td><td>" << lines[k].used
      << "</td><td>" << lines[k].diverged << "</td></tr>\n";
  h << "</table>\n";
  }
  if (!drawn.empty()) h << "<h2>Figures</h2>\n";
  for (const std::string& f : drawn)
    h << "<figure id=\"" << Html(f.substr(0, f.size() - 4)) << "\"><img alt=\"" << Html(f)
      << "\" src=\"data:image/png;base64," << Base64(ReadBinary(dir + "/" + f)) << "\"></figure>\n";
  h << "<h2>Resolved scenario</h2>\n<pre id=\"scenario\">" << Html(TrainConfiguration(job)) << "</pre>\n</body></html>\n";
  formats::WriteFileAtomic(dir + "/report.html", h.str());
  return drawn;
}

void WriteReportPage(const std::string& dir, const ReportPage& page) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" << Html(page.title)
    << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:2em;max-width:1200px}pre{background:#f6f6f6;padding:.6em;overflow-x:auto}"
    << "table.meta td{padding:.1em 1em .1em 0}img{max-width:100%;border:1px solid #ddd;margin:.5em 0}\n"
    << "</style></head><body>\n<h1>" << Html(page.title) << "</h1>\n"
    << "<table class=\"meta\" id=\"run\">\n"
    << "<tr><td>command line</td><td><code>" << Html(page.command_line) << "</code></td></tr>\n"
    << "<tr><td>wcs version</td><td>" << Html(WCS_VERSION) << "</td></tr>\n";
  for (const auto& [label, text] : page.details) h << "<tr><td>" << Html(label) << "</td><td>" << Html(text) << "</td></tr>\n";
  h << "</table>\n";
  for (const ReportBlock& b : page.tables)
    h << "<h2>" << Html(b.heading) << "</h2>\n<pre id=\"" << Html(b.id) << "\">" << Html(b.text) << "</pre>\n";
  std::vector<std::string> present;
  for (const std::string& f : page.figures)
    if (std::ifstream(dir + "/" + f, std::ios::binary)) present.push_back(f);
  if (!present.empty()) h << "<h2>Figures</h2>\n";
  for (const std::string& f : present) {
    std::string stem = f.size() > 4 && f.compare(f.size() - 4, 4, ".png") == 0 ? f.substr(0, f.size() - 4) : f;
    if (stem.rfind("fig-", 0) != 0) stem = "fig-" + stem;
    h << "<figure id=\"" << Html(stem) << "\"><img alt=\"" << Html(f) << "\" src=\"data:image/png;base64,"
      << Base64(ReadBinary(dir + "/" + f)) << "\"></figure>\n";
  }
  for (const ReportBlock& b : page.inputs)
    h << "<h2>" << Html(b.heading) << "</h2>\n<pre id=\"" << Html(b.id) << "\">" << Html(b.text) << "</pre>\n";
  h << "</body></html>\n";
  formats::WriteFileAtomic(dir + "/report.html", h.str());
}

}  // namespace wcs::studies

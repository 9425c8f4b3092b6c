#include "wcs/studies/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/studies/figures.h"
#include "wcs/version.h"

namespace wcs::studies {

const std::vector<std::string> kReportFiles = {"report.html", "fig-costs.csv", "fig-paired.csv", "fig-plants.csv"};

namespace {

// Tableau 10: distinct, colour-blind-aware, in the order policies are listed.
const char* const kPolicyColours[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f",
                                      "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"};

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

// Log axes: ticks at every power of ten with the 2 and 5 between labelled too when the range is
// under three decades, so that a short axis shows more than one labelled tick.
std::string LogAxis(const char* axis, double lo, double hi) {
  std::ostringstream os;
  os << "set logscale " << axis << "\nset format " << axis << " '%g'\n";
  if (lo > 0 && hi > lo && std::log10(hi / lo) < 3.0) {
    os << "set " << axis << "tics (";
    bool first = true;
    for (int d = static_cast<int>(std::floor(std::log10(lo))) - 1; d <= static_cast<int>(std::ceil(std::log10(hi))); ++d)
      for (double m : {1.0, 2.0, 5.0}) {
        const double v = m * std::pow(10.0, d);
        os << (first ? "" : ", ") << formats::FormatDouble(v);
        first = false;
      }
    os << ")\n";
  }
  return os.str();
}

}  // namespace

std::string PolicyColour(std::size_t k) { return kPolicyColours[k % 10]; }

std::vector<std::string> WriteRunReport(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                                        const RunInfo& info, bool figures, const ReportExtras& extras) {
  formats::EnsureDirectory(dir);
  const std::size_t P = ev.policies.size();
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
  auto draw = [&](const std::string& name, const std::string& script) {
    try {
      RunGnuplot(dir, name, script);
      drawn.push_back(name + ".png");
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
         << "set output 'fig-per-plant.png'\nset multiplot layout 2,1 title 'per-plant breakdown'\n"
         << "set lmargin at screen 0.1\nset rmargin at screen 0.97\n"
         << "set xrange [-0.5:" << system.m() - 0.5 << "]\nset xtics rotate by -30\n"
         << "set key outside top center horizontal\n"
         << "set ylabel 'mean cost of the plant'\n" << LogAxis("y", pmin, pmax) << "plot ";
      for (std::size_t k = 0; k < P; ++k)
        os << (k ? ", \\\n     " : "") << "'fig-plants.csv' every ::1 using 1:" << k + 3 << (k ? "" : ":xtic(2)")
           << " with linespoints pt 7 lw 2 lc rgb '" << PolicyColour(k) << "' title " << Quote(ev.policies[k].name);
      os << "\nunset logscale y\nset format y '%g'\nset ytics auto\nunset key\nset yrange [0:1]\n"
         << "set ylabel 'share of packets delivered'\nplot ";
      for (std::size_t k = 0; k < P; ++k)
        os << (k ? ", \\\n     " : "") << "'fig-plants.csv' every ::1 using 1:" << P + k + 3 << (k ? "" : ":xtic(2)")
           << " with linespoints pt 7 lw 2 lc rgb '" << PolicyColour(k) << "' notitle";
      os << "\nunset multiplot\n";
      draw("fig-per-plant", os.str());
    }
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
  std::vector<std::string> embedded = drawn;
  embedded.insert(embedded.end(), extras.figures.begin(), extras.figures.end());
  if (!embedded.empty()) h << "<h2>Figures</h2>\n";
  for (const std::string& f : embedded)
    h << "<figure><img alt=\"" << Html(f) << "\" src=\"data:image/png;base64," << Base64(ReadBinary(dir + "/" + f))
      << "\"></figure>\n";
  h << "<h2>Resolved scenario</h2>\n<pre id=\"scenario\">" << Html(formats::ResolvedScenarioYaml(system.spec()))
    << "</pre>\n</body></html>\n";
  formats::WriteFileAtomic(dir + "/report.html", h.str());
  return drawn;
}

}  // namespace wcs::studies

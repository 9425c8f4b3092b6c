#include "wcs/studies/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "wcs/formats/output.h"

namespace wcs::studies {

namespace {
const char* kHeader =
    "set terminal pngcairo size 1000,640 enhanced font 'Sans,11'\n"
    "set datafile separator ','\n"
    "set key outside right top\n"
    "set grid\n";

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}
// m * 10^d without the rounding of m * 0.1 * ... (2 / 10 is the double nearest 0.2).
double Scaled(double m, int d) { return d >= 0 ? m * std::pow(10.0, d) : m / std::pow(10.0, -d); }

}  // namespace

const std::vector<std::string>& Palette() {
  static const std::vector<std::string> kPalette = {
      "#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
      "#9c755f", "#bab0ac", "#0000ff", "#ff00dd", "#0055dd", "#00dd00", "#ff0000", "#770077",
      "#ff3399", "#ff99ff", "#335533", "#9933dd", "#773300", "#777700", "#7799ff", "#77bb00"};
  return kPalette;
}

std::string SeriesColour(std::size_t i) { return Palette()[i % Palette().size()]; }

std::string SeriesStyle(std::size_t i) {
  return "lc rgb '" + SeriesColour(i) + "' dt " + std::to_string(1 + i / Palette().size() % 5);
}

std::vector<std::string> PolicyColours(const std::vector<std::string>& names) {
  static const std::vector<std::string> kFixed = {"equal", "control-aware", "myopic-optimal"};
  std::vector<int> index(names.size(), -1);
  std::vector<bool> taken(Palette().size(), false);
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto it = std::find(kFixed.begin(), kFixed.end(), names[k]);
    if (it != kFixed.end()) {
      index[k] = static_cast<int>(it - kFixed.begin());
      taken[index[k]] = true;
    }
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (index[k] >= 0) continue;
    std::size_t j = 0;
    while (j < taken.size() && taken[j]) ++j;
    index[k] = static_cast<int>(j < taken.size() ? j : k % taken.size());
    if (j < taken.size()) taken[j] = true;
  }
  std::vector<std::string> out;
  for (int i : index) out.push_back(Palette()[static_cast<std::size_t>(i)]);
  return out;
}

std::vector<double> LogTicks(double lo, double hi) {
  std::vector<double> ticks;
  if (!(lo > 0) || !(hi > lo) || !std::isfinite(hi)) return ticks;
  const double span = std::log10(hi / lo);
  const double slack = 1e-9 * (hi - lo);
  auto keep = [&](double v) {
    if (v >= lo - slack && v <= hi + slack) ticks.push_back(v);
  };
  const int d0 = static_cast<int>(std::floor(std::log10(lo))), d1 = static_cast<int>(std::ceil(std::log10(hi)));
  if (span >= 1.0) {
    // Wide: powers of ten, every k-th over more than 8 decades (at most 9 labels); 1-2-5 under 3.
    const int k = span > 8.0 ? static_cast<int>(std::ceil(span / 8.0)) : 1;
    const std::vector<double> mantissas = span < 3.0 ? std::vector<double>{1, 2, 5} : std::vector<double>{1};
    for (int d = d0; d <= d1; ++d)
      if (((d % k) + k) % k == 0)
        for (double m : mantissas) keep(Scaled(m, d));
    return ticks;
  }
  // Narrow (under a decade): a log axis is nearly linear there, so round values 1, 2 or 5 x 10^e
  // apart, the step giving 3 to 10 ticks.
  for (int e = d1; e >= d0 - 3; --e)
    for (double s : {5.0, 2.0, 1.0}) {
      const double step = Scaled(s, e);
      const long long a = static_cast<long long>(std::ceil((lo - slack) / step)), b = static_cast<long long>(std::floor((hi + slack) / step));
      if (b - a + 1 >= 3) {
        for (long long i = a; i <= b; ++i) ticks.push_back(e >= 0 ? i * s * std::pow(10.0, e) : i * s / std::pow(10.0, -e));
        return ticks;
      }
    }
  return ticks;
}

std::string LogAxisCommands(const std::string& axis, double lo, double hi) {
  std::ostringstream os;
  os << "set logscale " << axis << "\n";
  const std::vector<double> ticks = LogTicks(lo, hi);
  if (ticks.empty()) return os.str() + "set format " + axis + " '%g'\n";
  os << "set " << axis << "tics (";
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    char label[32];
    std::snprintf(label, sizeof label, "%g", ticks[i]);
    os << (i ? ", " : "") << "\"" << label << "\" " << formats::FormatDouble(ticks[i]);
  }
  os << ")\n";
  return os.str();
}

std::string PanelMargins(int row, int col, int rows, int cols, double left, double right, double bottom, double top,
                         double hgap, double vgap) {
  const double w = (right - left - (cols - 1) * hgap) / cols, h = (top - bottom - (rows - 1) * vgap) / rows;
  const double l = left + col * (w + hgap), t = top - row * (h + vgap);
  char buf[200];
  std::snprintf(buf, sizeof buf, "set lmargin at screen %.4g\nset rmargin at screen %.4g\nset tmargin at screen %.4g\nset bmargin at screen %.4g\n",
                l, l + w, t, t - h);
  return buf;
}

bool GnuplotAvailable() {
  static const bool available = std::system("gnuplot -e \"set terminal pngcairo\" >/dev/null 2>&1") == 0;
  return available;
}

bool RunGnuplot(const std::string& dir, const std::string& name, const std::string& script) {
  formats::WriteFileAtomic(dir + "/" + name + ".gp", script);
  // gnuplot and the shell write into the files they open: in a staging folder (OutputDirectory)
  // those may be hard links to the previous run's, which must stay as they were until Commit().
  std::remove((dir + "/" + name + ".png").c_str());
  std::remove((dir + "/" + name + ".gp.log").c_str());
  const std::string cmd = "cd '" + dir + "' && gnuplot '" + name + ".gp' 2>'" + name + ".gp.log' && rm -f '" + name + ".gp.log'";
  if (std::system(cmd.c_str()) == 0) return true;
  std::fprintf(stderr, "wcs: warning: gnuplot could not draw %s/%s.png (see %s.gp.log); the results are written\n", dir.c_str(),
               name.c_str(), name.c_str());
  return false;
}

void GnuplotBatch::Add(const std::string& name, const std::string& script) {
  formats::WriteFileAtomic(dir_ + "/" + name + ".gp", script);
  std::remove((dir_ + "/" + name + ".png").c_str());  // as RunGnuplot: never write into a staged link
  std::remove((dir_ + "/" + name + ".gp.log").c_str());
  figures_.emplace_back(name, script);
}

std::vector<std::string> GnuplotBatch::Draw() {
  std::vector<std::string> drawn;
  if (figures_.empty()) return drawn;
  const std::string log = dir_ + "/figures.gp.log";
  std::remove(log.c_str());
  const std::string cmd = "cd '" + dir_ + "' && gnuplot 2>figures.gp.log";
  bool ok = false;
  if (FILE* pipe = ::popen(cmd.c_str(), "w")) {
    for (const auto& f : figures_) std::fprintf(pipe, "load '%s.gp'\nreset session\n", f.first.c_str());
    ok = ::pclose(pipe) == 0;
  }
  std::remove(log.c_str());
  if (ok) {
    for (const auto& f : figures_) drawn.push_back(f.first + ".png");
  } else {
    for (const auto& f : figures_)
      if (RunGnuplot(dir_, f.first, f.second)) drawn.push_back(f.first + ".png");
  }
  figures_.clear();
  return drawn;
}

std::string TrainingCurveScript(const std::string& title, int window) {
  std::ostringstream os;
  os << kHeader << "set output 'fig-training.png'\n"
     << "set title " << Quote(title) << "\nset xlabel 'iteration'\nset ylabel 'discounted training cost (batch mean)'\n"
     << "set logscale y\n"
     << "plot 'training-curve.csv' every ::1 using 1:2 with lines lc rgb '#a0c4e8' title 'batch mean', \\\n"
     << "     '' every ::1 using 1:3 with lines lw 2 lc rgb '#1f4e99' title 'moving average (" << window << ")'\n";
  return os.str();
}

// `using 'time':(COLUMN of episode E, else NaN)`: one episode of a trajectory CSV that may hold
// several (the episode column), the k = T row's empty cells missing.
static std::string EpisodeColumn(const std::string& column, unsigned long long episode) {
  return "(column('episode') == " + std::to_string(episode) + " ? column(" + Quote(column) + ") : NaN)";
}

std::string EpisodeScript(const std::string& csv, const std::vector<std::string>& plants, const std::vector<std::string>& state_columns,
                          unsigned long long episode, const std::string& title) {
  // Three panels with the same margins (aligned time axes), plant i in SeriesStyle(i) in all of
  // them, the key of the plants once, right of the panels.
  std::ostringstream os;
  os << "set terminal pngcairo size 1000,900 enhanced font 'Sans,10'\nset datafile separator ','\nset datafile missing ''\n"
     << "set grid\nset output 'fig-episode.png'\nset multiplot title " << Quote(title) << "\n";
  int row = 0;
  auto panel = [&](const std::string& ylabel, const std::function<std::string(std::size_t)>& column, bool steps) {
    os << PanelMargins(row, 0, 3, 1, 0.09, 0.84, 0.07, 0.93, 0.0, 0.04)
       << (row == 2 ? "set xlabel 'time (s)'\nset format x '%g'\n" : "unset xlabel\nset format x ''\n")
       << (row == 0 ? "set key at screen 0.86,0.93 left top Left reverse samplen 2\n" : "unset key\n")
       << "set ylabel " << Quote(ylabel) << "\nplot ";
    for (std::size_t i = 0; i < plants.size(); ++i)
      os << (i ? ", \\\n     " : "") << Quote(csv) << " using (column('time')):" << EpisodeColumn(column(i), episode)
         << " with " << (steps ? "steps" : "lines") << " lw 1.5 " << SeriesStyle(i) << " title " << Quote(plants[i]);
    os << "\n";
    ++row;
  };
  panel("state", [&](std::size_t i) { return state_columns[i]; }, false);
  panel("fading h", [&](std::size_t i) { return plants[i] + ".h"; }, true);
  panel("power p", [&](std::size_t i) { return plants[i] + ".p"; }, true);
  os << "unset multiplot\n";
  return os.str();
}

std::string StatesByPolicyScript(const std::vector<std::string>& csvs, const std::vector<std::string>& titles,
                                 const std::vector<std::string>& plants, const std::vector<std::string>& state_columns,
                                 unsigned long long episode) {
  // One panel per policy with the same margins and the same plant styles; the key once.
  const int n = static_cast<int>(csvs.size());
  std::ostringstream os;
  os << "set terminal pngcairo size 1000," << 260 * csvs.size() + 60 << " enhanced font 'Sans,10'\n"
     << "set datafile separator ','\nset datafile missing ''\nset grid\nset output 'fig-states-by-policy.png'\n"
     << "set multiplot title 'states of one test episode under each policy (same random draws)'\n"
     << "set ylabel 'x'\n";
  const double top = 1.0 - 75.0 / (260.0 * n + 60), bottom = 45.0 / (260.0 * n + 60);
  for (int k = 0; k < n; ++k) {
    os << PanelMargins(k, 0, n, 1, 0.09, 0.84, bottom, top, 0.0, 0.25 / std::max(1, n))
       << (k == n - 1 ? "set xlabel 'time (s)'\nset format x '%g'\n" : "unset xlabel\nset format x ''\n")
       << (k == 0 ? "set key at screen 0.86," + formats::FormatDouble(top) + " left top Left reverse samplen 2\n" : std::string("unset key\n"))
       << "set title " << Quote(titles[static_cast<std::size_t>(k)]) << "\nplot ";
    for (std::size_t i = 0; i < state_columns.size(); ++i)
      os << (i ? ", " : "") << Quote(csvs[static_cast<std::size_t>(k)]) << " using (column('time')):"
         << EpisodeColumn(state_columns[i], episode) << " with lines lw 1.5 " << SeriesStyle(i) << " title "
         << Quote(i < plants.size() ? plants[i] : state_columns[i]);
    os << "\n";
  }
  os << "unset multiplot\n";
  return os.str();
}

std::string PolicySliceScript(const std::string& title) {
  std::ostringstream os;
  os << kHeader << "set output 'fig-policy-slice.png'\nset title " << Quote(title) << "\n"
     << "set xlabel 'state x_1'\nset ylabel 'fading h_1'\nset cblabel 'power p_1'\n"
     << "set palette rgbformulae 33,13,10\nunset key\n"
     << "plot 'slice.csv' skip 1 using 1:2:3 with image\n";
  return os.str();
}

std::string TestComparisonScript(const std::vector<std::string>& policies, int shown, const std::string& title) {
  std::ostringstream os;
  os << kHeader << "set output 'fig-test-comparison.png'\nset title " << Quote(title) << "\n"
     << "set xlabel 'test episode'\nset ylabel 'test cost'\nset logscale y\nplot ";
  for (std::size_t j = 0; j < policies.size(); ++j)
    os << (j ? ", \\\n     " : "") << "'eval-wide.csv' every ::1::" << shown << " using 1:" << j + 2
       << " with linespoints pt 7 ps 0.5 title " << Quote(policies[j]);
  os << "\n";
  return os.str();
}

}  // namespace wcs::studies

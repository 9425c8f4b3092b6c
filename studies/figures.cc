#include "wcs/studies/figures.h"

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
}  // namespace

bool GnuplotAvailable() {
  return std::system("gnuplot -e \"set terminal pngcairo\" >/dev/null 2>&1") == 0;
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
  std::ostringstream os;
  os << "set terminal pngcairo size 1000,900 enhanced font 'Sans,10'\nset datafile separator ','\nset datafile missing ''\n"
     << "set grid\nset output 'fig-episode.png'\nset multiplot layout 3,1 title " << Quote(title) << "\n"
     << "set key outside right top\nset xlabel 'time (s)'\n";
  auto panel = [&](const std::string& ylabel, const std::function<std::string(std::size_t)>& column, bool steps) {
    os << "set ylabel " << Quote(ylabel) << "\nplot ";
    for (std::size_t i = 0; i < plants.size(); ++i)
      os << (i ? ", \\\n     " : "") << Quote(csv) << " using (column('time')):" << EpisodeColumn(column(i), episode)
         << " with " << (steps ? "steps" : "lines") << " title " << Quote(plants[i]);
    os << "\n";
  };
  panel("state", [&](std::size_t i) { return state_columns[i]; }, false);
  panel("fading h", [&](std::size_t i) { return plants[i] + ".h"; }, true);
  panel("power p", [&](std::size_t i) { return plants[i] + ".p"; }, true);
  os << "unset multiplot\n";
  return os.str();
}

std::string StatesByPolicyScript(const std::vector<std::string>& csvs, const std::vector<std::string>& titles,
                                 const std::vector<std::string>& state_columns, unsigned long long episode) {
  std::ostringstream os;
  os << "set terminal pngcairo size 1000," << 260 * csvs.size() + 60 << " enhanced font 'Sans,10'\n"
     << "set datafile separator ','\nset datafile missing ''\nset grid\nset output 'fig-states-by-policy.png'\n"
     << "set multiplot layout " << csvs.size() << ",1 title 'states of one test episode under each policy (same random draws)'\n"
     << "unset key\nset xlabel 'time (s)'\nset ylabel 'x'\n";
  for (std::size_t k = 0; k < csvs.size(); ++k) {
    os << "set title " << Quote(titles[k]) << "\nplot ";
    for (std::size_t i = 0; i < state_columns.size(); ++i)
      os << (i ? ", " : "") << Quote(csvs[k]) << " using (column('time')):" << EpisodeColumn(state_columns[i], episode)
         << " with lines";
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

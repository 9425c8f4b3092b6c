#include "wcs/formats/dp_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <vector>

#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/rl/dp.h"
#include "wcs/version.h"

namespace wcs::formats {

namespace {

constexpr const char* kFormat = "wcs-dp-table";
constexpr int kFormatVersion = 1;
constexpr long long kMaxNodes = 2000;
constexpr long long kMaxHorizon = 100000;
constexpr long long kMaxValues = 60000000;  // every step's grid, ~0.5 GB as doubles

std::string Shown(const std::string& s) { return "'" + (s.size() > 40 ? s.substr(0, 40) + "..." : s) + "'"; }

// Reads the table line by line; every error is "PATH:LINE: KEY: expected ..., got ...".
class Reader {
 public:
  Reader(const std::string& text, const std::string& path) : text_(text), path_(path) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& expected, const std::string& got) const {
    throw InputError(path_ + ":" + std::to_string(line_) + ": " + key + ": expected " + expected + ", got " + got);
  }

  // The next line that is not a comment, split at spaces; false at the end of the text.
  bool Next() {
    while (pos_ < text_.size()) {
      std::size_t end = text_.find('\n', pos_);
      if (end == std::string::npos) end = text_.size();
      std::string line = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++line_;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      words_.clear();
      std::istringstream in(line);
      std::string w;
      while (in >> w) words_.push_back(w);
      if (!words_.empty()) return true;
    }
    ++line_;
    return false;
  }

  // The next line, which must start with `key`; returns the words after it (exactly `count`, or
  // any number when count < 0).
  std::vector<std::string> Line(const std::string& key, int count) {
    if (!Next()) Fail(key, "a line '" + key + " ...'", "the end of the file (truncated?)");
    if (words_[0] != key) Fail(key, "a line '" + key + " ...'", "a line starting with " + Shown(words_[0]));
    std::vector<std::string> rest(words_.begin() + 1, words_.end());
    if (count >= 0 && static_cast<int>(rest.size()) != count)
      Fail(key, std::to_string(count) + " value" + (count == 1 ? "" : "s"), std::to_string(rest.size()));
    return rest;
  }

  double Number(const std::string& key, const std::string& word) const {
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(word.c_str(), &end);
    if (word.empty() || end != word.c_str() + word.size() || errno == ERANGE || !std::isfinite(v))
      Fail(key, "a finite number", Shown(word));
    return v;
  }
  long long Integer(const std::string& key, const std::string& word, long long lo, long long hi) const {
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(word.c_str(), &end, 10);
    if (word.empty() || end != word.c_str() + word.size() || errno == ERANGE || v < lo || v > hi)
      Fail(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", Shown(word));
    return v;
  }
  double Positive(const std::string& key, const std::string& word) const {
    const double v = Number(key, word);
    if (!(v > 0)) Fail(key, "a number > 0", Shown(word));
    return v;
  }
  const std::vector<std::string>& words() const { return words_; }
  int line() const { return line_; }

 private:
  const std::string& text_;
  const std::string& path_;
  std::size_t pos_ = 0;
  int line_ = 0;
  std::vector<std::string> words_;
};

// Where LoadDpTable's checks against the system point.
struct KeyLines {
  int scenario_hash = 0, horizon = 0, power_budget = 0, plants = 0;
};

policy::DpTable Parse(const std::string& text, const std::string& path, KeyLines* lines);

}  // namespace

std::string DpTableText(const policy::DpTable& t) {
  std::string s;
  s.reserve(64 + t.next_value.size() * (t.next_value.empty() ? 0 : t.next_value[0].size()) * 24);
  s += "# wcs dp table: the smoothed costs-to-go Vbar_{t+1} / omega of the dynamic program at the grid nodes\n";
  s += "# (docs/optimality.md, \"The table file\"); read by --policy dp:FILE\n";
  s += std::string("format ") + kFormat + "\n";
  s += "format_version " + std::to_string(kFormatVersion) + "\n";
  s += std::string("wcs_version ") + WCS_VERSION + "\n";
  s += "scenario " + (t.scenario.empty() ? std::string("-") : t.scenario) + "\n";
  s += "scenario_hash " + (t.scenario_hash.empty() ? std::string("-") : t.scenario_hash) + "\n";
  s += "horizon " + std::to_string(t.horizon) + "\n";
  s += "power_budget " + FormatDouble(t.p_max) + "\n";
  s += "action_points " + std::to_string(t.action_points) + "\n";
  s += "plants " + std::to_string(t.m()) + "\n";
  for (int i = 0; i < t.m(); ++i) {
    const policy::DpPlant& p = t.plants[i];
    const policy::DpAxis& a = t.grid.axes[i];
    s += "plant " + std::to_string(i) + " " + FormatDouble(p.a_open) + " " + FormatDouble(p.a_closed) + " " +
         FormatDouble(p.cost_q) + " " + FormatDouble(p.noise_var) + " " + FormatDouble(p.initial_var) + " " +
         FormatDouble(p.fading_rate) + " " + FormatDouble(p.x_op) + " " + FormatDouble(a.scale) + " " +
         std::to_string(a.nodes) + " " + FormatDouble(a.xi_max) + "\n";
  }
  s += "value " + FormatDouble(t.value) + "\n";
  s += "error_bound " + FormatDouble(t.error_bound) + "\n";
  const int n_last = t.grid.axes.back().nodes;
  for (int step = 0; step < t.horizon; ++step) {
    s += "step " + std::to_string(step) + "\n";
    const std::vector<double>& g = t.next_value[step];
    for (std::size_t k = 0; k < g.size(); ++k) {
      s += FormatDouble(g[k]);
      s += (k + 1) % n_last == 0 ? '\n' : ' ';
    }
  }
  s += "end\n";
  return s;
}

policy::DpTable ParseDpTable(const std::string& text, const std::string& path) {
  KeyLines lines;
  return Parse(text, path, &lines);
}

namespace {

policy::DpTable Parse(const std::string& text, const std::string& path, KeyLines* lines) {
  Reader r(text, path);
  policy::DpTable t;
  if (r.Line("format", 1)[0] != kFormat) r.Fail("format", std::string("'") + kFormat + "'", Shown(r.words()[1]));
  const long long version = r.Integer("format_version", r.Line("format_version", 1)[0], 1, 1000000);
  if (version != kFormatVersion)
    r.Fail("format_version", std::to_string(kFormatVersion) + " (this wcs is " WCS_VERSION ")", std::to_string(version));
  r.Line("wcs_version", 1);
  t.scenario = r.Line("scenario", 1)[0];
  t.scenario_hash = r.Line("scenario_hash", 1)[0];
  lines->scenario_hash = r.line();
  t.horizon = static_cast<int>(r.Integer("horizon", r.Line("horizon", 1)[0], 1, kMaxHorizon));
  lines->horizon = r.line();
  t.p_max = r.Positive("power_budget", r.Line("power_budget", 1)[0]);
  lines->power_budget = r.line();
  t.action_points = static_cast<int>(r.Integer("action_points", r.Line("action_points", 1)[0], 3, 100000));
  const int m = static_cast<int>(r.Integer("plants", r.Line("plants", 1)[0], 1, 2));
  lines->plants = r.line();
  long long grid_size = 1;
  for (int i = 0; i < m; ++i) {
    const std::vector<std::string> w = r.Line("plant", 11);
    if (r.Integer("plant", w[0], i, i) != i) r.Fail("plant", "plant " + std::to_string(i), Shown(w[0]));
    policy::DpPlant p;
    const std::string key = "plant " + std::to_string(i);
    p.a_open = r.Number(key + " a_open", w[1]);
    p.a_closed = r.Number(key + " a_closed", w[2]);
    p.cost_q = r.Number(key + " cost", w[3]);
    if (p.cost_q < 0) r.Fail(key + " cost", "a number >= 0", Shown(w[3]));
    p.noise_var = r.Number(key + " noise", w[4]);
    p.initial_var = r.Number(key + " initial", w[5]);
    if (p.noise_var < 0 || p.initial_var < 0) r.Fail(key + " noise", "variances >= 0", Shown(w[4]) + " " + Shown(w[5]));
    p.fading_rate = r.Positive(key + " fading_rate", w[6]);
    p.x_op = r.Number(key + " x_op", w[7]);
    policy::DpAxis a;
    a.scale = r.Positive(key + " scale", w[8]);
    p.scale = a.scale;
    a.nodes = static_cast<int>(r.Integer(key + " nodes", w[9], 4, kMaxNodes));
    a.xi_max = r.Positive(key + " xi_max", w[10]);
    if (a.xi_max > 100) r.Fail(key + " xi_max", "a number in (0, 100]", Shown(w[10]));
    grid_size *= a.nodes;
    t.plants.push_back(p);
    t.grid.axes.push_back(a);
  }
  if (grid_size * t.horizon > kMaxValues)
    r.Fail("horizon", "at most " + std::to_string(kMaxValues) + " values in all (horizon x grid nodes)",
           std::to_string(t.horizon) + " x " + std::to_string(grid_size));
  t.value = r.Number("value", r.Line("value", 1)[0]);
  t.error_bound = r.Number("error_bound", r.Line("error_bound", 1)[0]);
  const int n_last = t.grid.axes.back().nodes;
  const int rows = static_cast<int>(grid_size / n_last);
  t.next_value.resize(t.horizon);
  for (int step = 0; step < t.horizon; ++step) {
    const std::vector<std::string> w = r.Line("step", 1);
    if (r.Integer("step", w[0], step, step) != step) r.Fail("step", std::to_string(step), Shown(w[0]));
    std::vector<double>& g = t.next_value[step];
    g.reserve(static_cast<std::size_t>(grid_size));
    const std::string key = "step " + std::to_string(step);
    for (int row = 0; row < rows; ++row) {
      if (!r.Next()) r.Fail(key, std::to_string(rows) + " rows of " + std::to_string(n_last) + " values",
                            std::to_string(row) + " rows before the end of the file (truncated?)");
      if (static_cast<int>(r.words().size()) != n_last)
        r.Fail(key + " row " + std::to_string(row), std::to_string(n_last) + " values",
               std::to_string(r.words().size()) + " (starting with " + Shown(r.words()[0]) + ")");
      for (const std::string& word : r.words()) g.push_back(r.Number(key, word));
    }
  }
  r.Line("end", 0);
  if (r.Next()) r.Fail("end", "nothing after 'end'", "a line starting with " + Shown(r.words()[0]));
  return t;
}

}  // namespace

std::shared_ptr<const policy::DpTable> LoadDpTable(const std::string& path, const rl::System& system) {
  const std::string text = ReadTextFile(path, "the dp table", kMaxDpTableBytes);
  KeyLines lines;
  auto table = std::make_shared<policy::DpTable>(Parse(text, path, &lines));
  const std::string want = ScenarioHash(system.spec());
  WCS_REQUIRE(table->scenario_hash == want,
              path << ":" << lines.scenario_hash << ": scenario_hash: expected this scenario's " << want << " ('" << system.spec().name
                   << "'), got " << table->scenario_hash << ": the table was computed for scenario '" << table->scenario
                   << "' (compute one with wcs dp)");
  rl::DpPlants(system, system.spec().name);  // the scenario is one the dynamic program supports
  WCS_REQUIRE(table->m() == system.m(), path << ":" << lines.plants << ": plants: expected " << system.m() << ", got " << table->m());
  WCS_REQUIRE(table->p_max == system.spec().p_max,
              path << ":" << lines.power_budget << ": power_budget: expected the scenario's " << system.spec().p_max << ", got " << table->p_max);
  return table;
}

void CheckDpHorizons(const std::vector<std::string>& policies, int horizon) {
  for (const std::string& name : policies) {
    if (name.rfind("dp:", 0) != 0) continue;
    const std::string path = name.substr(3);
    const std::string text = ReadTextFile(path, "the dp table", kMaxDpTableBytes);
    KeyLines lines;
    const policy::DpTable t = Parse(text, path, &lines);
    WCS_REQUIRE(t.horizon == horizon, path << ":" << lines.horizon << ": horizon: the table was computed for " << t.horizon
                                           << " steps, the run has " << horizon
                                           << " (compute it with wcs dp --horizon " << horizon << ")");
  }
}

void RegisterDpPolicy(rl::PolicyRegistry& registry) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  if (registry.Contains("dp:x")) return;
  registry.RegisterWithArgument(
      "dp", "the exact dynamic-programming allocation from the table FILE of wcs dp --out (1 or 2 scalar plants)",
      [](const rl::System& system, const std::string& file) {
        return std::make_unique<policy::DpPolicy>(system.layout(), LoadDpTable(file, system), file);
      });
}

}  // namespace wcs::formats

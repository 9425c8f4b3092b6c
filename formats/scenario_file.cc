// Scenario files (YAML) <-> rl::ScenarioSpec. The format is described in docs/scenario-format.md;
// every error is one line "FILE:LINE: KEY.PATH: what was expected, what was found".

#include "wcs/formats/scenario_file.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/plants/expression_plant.h"
#include "wcs/plants/plant.h"

namespace wcs::formats {

namespace {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string FormatNumber(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  std::string s(buf, r.ptr);
  // "1e-06" is a float in YAML 1.2 but a string to YAML 1.1 readers (PyYAML): write "1.0e-06".
  const std::size_t e = s.find('e');
  if (e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

// A computed value for a message (6 significant digits).
std::string Short(double v) {
  std::ostringstream os;
  os << std::setprecision(6) << v;
  return os.str();
}

// Makes a string safe for a one-line message: newlines and tabs escaped, long text cut.
std::string OneLine(const std::string& s, std::size_t max_len = std::string::npos) {
  std::string out;
  for (char c : s) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else out += c;
  }
  if (out.size() > max_len) out = out.substr(0, max_len) + "...";
  return out;
}

std::string JoinList(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + items[i];
  return s;
}

std::string Join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string Index(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

std::string Size(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + "x" + std::to_string(c);
}

// How a node looks, for "got ..." in messages.
std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "nothing (an empty value)";
    case YAML::NodeType::Scalar:
      if (n.Tag() == "!") return "the quoted string '" + OneLine(n.Scalar(), 40) + "'";
      return "'" + OneLine(n.Scalar(), 40) + "'";
    case YAML::NodeType::Sequence:
      return n.size() == 0 ? "an empty list" : "a list of " + std::to_string(n.size()) + " entries";
    case YAML::NodeType::Map: {
      if (n.size() == 0) return "an empty map";
      std::vector<std::string> keys;
      for (auto it = n.begin(); it != n.end() && keys.size() < 4; ++it)
        keys.push_back(it->first.IsScalar() ? OneLine(it->first.Scalar(), 20) : "?");
      return "a map with keys " + JoinList(keys) + (n.size() > 4 ? ", ..." : "");
    }
    case YAML::NodeType::Undefined: return "nothing";
  }
  return "?";
}

// Strict number syntax: YAML 1.2 core-schema decimal floats and integers (no hex or octal).
bool IsDecimalNumber(const std::string& s) {
  std::size_t i = 0, n = s.size();
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == n;
}

bool IsNonFiniteLiteral(const std::string& s) {
  static const char* kLiterals[] = {".inf", "+.inf", "-.inf", ".Inf", "+.Inf", "-.Inf", ".INF",
                                    "+.INF", "-.INF", ".nan", ".NaN", ".NAN", "inf", "-inf",
                                    "nan", "infinity", "-infinity"};
  for (const char* l : kLiterals)
    if (s == l) return true;
  return false;
}

bool IsRuleKey(const std::string& k) { return k == "linspace" || k == "logspace" || k == "list"; }

bool IsRuleMap(const YAML::Node& n) {
  if (!n.IsMap()) return false;
  for (auto it = n.begin(); it != n.end(); ++it)
    if (it->first.IsScalar() && IsRuleKey(it->first.Scalar())) return true;
  return false;
}

// ---------------------------------------------------------------------------------------------
// Keys

const std::vector<std::string> kTopKeys = {
    "name", "sample_period", "dynamics", "power_budget", "seed", "plant_defaults", "plants",
    "observation", "loss_action", "discount", "train", "test", "integrator",
    "learner"};  // learner: options of wcs train, read by formats/learner_section.cc
const std::vector<std::string> kPerPlantKeys = {"controller", "process_noise", "initial_state",
                                                "cost", "fading_rate"};
const std::vector<std::string> kModels = {"scalar", "linear", "pendulum", "cartpole", "expression"};

std::vector<std::string> ModelParameters(const std::string& model) {
  if (model == "scalar") return {"alpha", "beta"};
  if (model == "linear") return {"Ac", "Bc"};
  if (model == "pendulum") return {"g", "length", "mass", "damping"};
  if (model == "cartpole") return {"g", "cart_mass", "pole_mass", "half_length"};
  if (model == "expression") return {"states", "inputs", "params", "f", "jacobian", "operating_point"};
  return {};
}

// ---------------------------------------------------------------------------------------------
// A value as one plant sees it: a node (for its text and line) and, when a generate rule gave a
// number, that number.

struct Src {
  YAML::Node node;
  std::string path;
  int line = 0;               // 1-based line to report
  bool has_number = false;    // set by linspace / logspace rules
  double number = 0.0;
  bool in_generate = false;   // the value belongs to a generate entry (rules are allowed)
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Provenance. A composed scenario tree holds nodes of several texts (the file, its base files,
// the --set values); yaml-cpp marks say line and column but not which text. As in a compiler's
// source manager, every text gets a range of "global" line numbers (the first text, the file
// named on the command line, starts at 1, so for a lone file global and file lines agree) and
// every node of a text is recorded with the text it came from. The loader passes global lines
// around as before; only the message formatting turns one back into "FILE:LINE" or "--set ...".

class ScenarioSources {
 public:
  struct Source {
    std::string name;          // the file as named, or "--set KEY=VALUE"
    bool is_override = false;  // a --set: messages name it without a line
    int first = 1;             // global number of its line 1
    int lines = 1;
  };

  int Add(std::string name, bool is_override, const std::string& text) {
    const int lines = 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    sources_.push_back({std::move(name), is_override, next_, lines});
    next_ += lines;
    return static_cast<int>(sources_.size()) - 1;
  }

  /// Records `tree` and everything under it (keys too) as written in source `source`.
  void Register(const YAML::Node& tree, int source) {
    const YAML::Mark m = tree.Mark();
    if (m.line >= 0) {
      auto& candidates = nodes_[std::make_tuple(m.pos, m.line, m.column)];
      for (const auto& c : candidates)
        if (c.first.is(tree)) return;  // an alias of a node already seen
      candidates.emplace_back(tree, source);
    }
    if (tree.IsMap()) {
      for (auto it = tree.begin(); it != tree.end(); ++it) {
        Register(it->first, source);
        Register(it->second, source);
      }
    } else if (tree.IsSequence()) {
      for (auto it = tree.begin(); it != tree.end(); ++it) Register(*it, source);
    }
  }

  /// The global line of a recorded node, or -1 (no mark, or a node made while composing).
  int GlobalLine(const YAML::Node& n) const {
    const YAML::Mark m = n.Mark();
    if (m.line < 0) return -1;
    const auto it = nodes_.find(std::make_tuple(m.pos, m.line, m.column));
    if (it == nodes_.end()) return -1;
    for (const auto& c : it->second)
      if (c.first.is(n)) return sources_[static_cast<std::size_t>(c.second)].first + m.line;
    return -1;
  }

  int GlobalLine(int source, int local_line) const {
    return local_line > 0 ? sources_[static_cast<std::size_t>(source)].first + local_line - 1 : 0;
  }

  /// The source a global line belongs to (the first source for lines <= 0).
  const Source& SourceOf(int global) const {
    std::size_t k = 0;
    for (std::size_t j = 0; j < sources_.size(); ++j)
      if (sources_[j].first <= global) k = j;
    return sources_[k];
  }

  /// "FILE:LINE", "FILE" (no line known) or "--set KEY=VALUE".
  std::string Where(int global) const {
    const Source& s = SourceOf(global);
    if (global <= 0 || s.is_override) return s.name;
    return s.name + ":" + std::to_string(global - s.first + 1);
  }

  /// A line for use inside a message: "line N" in the main file, "FILE:N" in a base file.
  std::string LineRef(int global) const {
    const Source& s = SourceOf(global);
    if (s.is_override) return s.name;
    const std::string n = std::to_string(global - s.first + 1);
    return &s == &sources_.front() ? "line " + n : s.name + ":" + n;
  }

  int LocalLine(int global) const {
    const Source& s = SourceOf(global);
    return global <= 0 || s.is_override ? 0 : global - s.first + 1;
  }

  /// True when `msg` already starts with a location of one of the sources.
  bool Located(const std::string& msg) const {
    for (const Source& s : sources_)
      if (msg.compare(0, s.name.size() + 1, s.name + ":") == 0) return true;
    return false;
  }

  const std::vector<Source>& sources() const { return sources_; }

 private:
  std::vector<Source> sources_;
  int next_ = 1;
  std::map<std::tuple<std::size_t, int, int>, std::vector<std::pair<YAML::Node, int>>> nodes_;
};

namespace {

// The sources of the scenario being parsed on this thread (set by ParseScenario for the duration
// of the parse), so that NodeLine gives global lines wherever it is called.
thread_local const ScenarioSources* t_sources = nullptr;

class ActiveSources {
 public:
  explicit ActiveSources(const ScenarioSources* s) : saved_(t_sources) { t_sources = s; }
  ~ActiveSources() { t_sources = saved_; }
  ActiveSources(const ActiveSources&) = delete;
  ActiveSources& operator=(const ActiveSources&) = delete;

 private:
  const ScenarioSources* saved_;
};

// The (global) 1-based line of a node, else `fallback`.
int NodeLine(const YAML::Node& n, int fallback) {
  if (t_sources) {
    const int line = t_sources->GlobalLine(n);
    return line > 0 ? line : fallback;
  }
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : fallback;
}

// One entry of a map. Errors about its value name the key's line: a block value (a map, a list of
// rows) starts on a later line, and an empty value has no line of its own.
struct Entry {
  std::string key;
  YAML::Node key_node;
  YAML::Node value;
  int key_line = 0;
};

// The context of a generated plant: which one of how many.
struct Gen {
  bool active = false;
  int index = 0;  // 0-based
  int count = 1;
};

class Loader {
 public:
  explicit Loader(std::string file, const ScenarioSources* sources = nullptr)
      : file_(std::move(file)), sources_(sources) {}

  // `line` is a global line (see ScenarioSources); <= 0 names the file without a line.
  [[noreturn]] void Fail(int line, const std::string& path, const std::string& what) const {
    std::string msg = sources_ ? sources_->Where(line) : file_;
    if (!sources_ && line > 0) msg += ":" + std::to_string(line);
    msg += ": ";
    if (!path.empty()) msg += path + ": ";
    msg += what;
    throw InputError(OneLine(msg));
  }
  [[noreturn]] void Fail(const Src& s, const std::string& what) const { Fail(s.line, s.path, what); }

  // A map node as a list of entries. Checks: it is a map, keys are scalars, no key twice, every
  // key is in `allowed` (when given). `allowed_note` is appended to unknown-key messages.
  struct MapView {
    YAML::Node node;
    std::string path;
    int line = 0;
    std::vector<Entry> entries;
    const Entry* Find(const std::string& key) const {
      for (const Entry& e : entries)
        if (e.key == key) return &e;
      return nullptr;
    }
  };

  MapView ReadMap(const Src& s, const std::vector<std::string>* allowed,
                  const std::string& allowed_note = "") const {
    if (!s.node.IsMap()) Fail(s, "expected a map of keys, got " + Describe(s.node));
    MapView v;
    v.node = s.node;
    v.path = s.path;
    v.line = s.line;
    for (auto it = s.node.begin(); it != s.node.end(); ++it) {
      Entry e;
      e.key_node = it->first;
      e.value = it->second;
      e.key_line = NodeLine(it->first, s.line);
      if (!it->first.IsScalar())
        Fail(e.key_line, s.path, "expected keys that are plain names, got " + Describe(it->first) + " as a key");
      e.key = it->first.Scalar();
      const std::string kpath = Join(s.path, e.key);
      if (allowed && std::find(allowed->begin(), allowed->end(), e.key) == allowed->end())
        Fail(e.key_line, kpath,
             "unknown key '" + OneLine(e.key, 40) + "', expected one of " + JoinList(*allowed) + allowed_note);
      if (const Entry* first = v.Find(e.key))
        Fail(e.key_line, kpath, "expected each key once, got '" + e.key + "' again (first at " +
                                    LineRef(first->key_line) + ")");
      v.entries.push_back(e);
    }
    return v;
  }

  Src ValueOf(const MapView& m, const Entry& e) const {
    Src s;
    s.node = e.value;
    s.path = Join(m.path, e.key);
    s.line = e.key_line;
    return s;
  }

  // The value of `key` in `m`, if it is there.
  std::optional<Src> Get(const MapView& m, const std::string& key) const {
    const Entry* e = m.Find(key);
    if (!e) return std::nullopt;
    return ValueOf(m, *e);
  }

  Src Require(const MapView& m, const std::string& key, const std::string& what) const {
    const Entry* e = m.Find(key);
    if (!e) Fail(m.line, Join(m.path, key), "missing required key '" + key + "' (" + what + ")");
    return ValueOf(m, *e);
  }

  // In a generate entry, a rule {linspace: [a, b]}, {logspace: [a, b]} or {list: [...]} gives
  // plant `g.index` its own value. Elsewhere the value is returned as it is.
  Src Pick(Src s, const Gen& g) const {
    s.in_generate = g.active;
    if (!g.active || !IsRuleMap(s.node)) return s;
    if (s.node.size() != 1)
      Fail(s, "expected a rule with exactly one key (linspace, logspace or list), got " + Describe(s.node));
    const auto it = s.node.begin();
    const std::string rule = it->first.Scalar();
    Src arg;
    arg.node = it->second;
    arg.path = Join(s.path, rule);
    arg.line = it->second.IsNull() ? NodeLine(it->first, s.line) : NodeLine(it->second, s.line);
    if (!arg.node.IsSequence())
      Fail(arg, "expected a list, got " + Describe(arg.node));
    if (rule == "list") {
      if (static_cast<int>(arg.node.size()) != g.count)
        Fail(arg, "expected " + std::to_string(g.count) + " values (one per generated plant, count " +
                      std::to_string(g.count) + "), got " + std::to_string(arg.node.size()));
      Src item;
      item.in_generate = true;
      item.node = arg.node[static_cast<std::size_t>(g.index)];
      item.path = Index(arg.path, static_cast<std::size_t>(g.index));
      item.line = item.node.IsNull() ? arg.line : NodeLine(item.node, arg.line);
      return item;
    }
    if (arg.node.size() != 2)
      Fail(arg, "expected two values [first, last], got " + std::to_string(arg.node.size()));
    Src a{arg.node[0], Index(arg.path, 0), NodeLine(arg.node[0], arg.line)};
    Src b{arg.node[1], Index(arg.path, 1), NodeLine(arg.node[1], arg.line)};
    a.in_generate = b.in_generate = true;
    const double lo = Number(a), hi = Number(b);
    const int n = g.count, i = g.index;
    double v;
    if (rule == "linspace") {
      // numpy.linspace(lo, hi, n): start + i * step, the last value exactly hi.
      if (n == 1) v = lo;
      else if (i == n - 1) v = hi;
      else v = lo + i * ((hi - lo) / (n - 1));
    } else {
      if (!(lo > 0)) Fail(a, "expected a number > 0 (logspace is geometric), got " + FormatNumber(lo));
      if (!(hi > 0)) Fail(b, "expected a number > 0 (logspace is geometric), got " + FormatNumber(hi));
      // numpy.geomspace(lo, hi, n): 10^linspace(log10 lo, log10 hi), the ends exactly lo and hi.
      const double l0 = std::log10(lo), l1 = std::log10(hi);
      if (i == 0) v = lo;
      else if (i == n - 1) v = hi;
      else v = std::pow(10.0, l0 + i * ((l1 - l0) / (n - 1)));
    }
    s.has_number = true;
    s.number = v;
    return s;
  }

  // ---- scalars

  double Number(const Src& s) const {
    if (s.has_number) return s.number;
    const YAML::Node& n = s.node;
    if (IsRuleMap(n))
      Fail(s, "expected a number, got a rule {" + n.begin()->first.Scalar() + ": ...}" +
                  (s.in_generate ? " inside a rule (rules cannot be nested)"
                                 : " (linspace, logspace and list rules are allowed only inside a generate entry)"));
    if (n.IsMap() && s.in_generate)
      Fail(s, "expected a number or a rule ({linspace: [a, b]}, {logspace: [a, b]} or {list: [...]}), got " +
                  Describe(n));
    if (!n.IsScalar()) Fail(s, "expected a number, got " + Describe(n));
    if (n.Tag() == "!") Fail(s, "expected a number, got " + Describe(n));
    const std::string& t = n.Scalar();
    if (IsNonFiniteLiteral(t)) Fail(s, "expected a finite number, got '" + t + "'");
    if (!IsDecimalNumber(t)) Fail(s, "expected a number, got " + Describe(n));
    double v = 0;
    const char* b = t.data() + (t[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(b, t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v))
      Fail(s, "expected a finite number, got '" + OneLine(t, 40) + "'");
    return v;
  }

  double Positive(const Src& s, const std::string& unit = "") const {
    const double v = Number(s);
    if (!(v > 0)) Fail(s, "expected a number > 0" + unit + ", got " + FormatNumber(v));
    return v;
  }

  double NonNegative(const Src& s, const std::string& unit = "") const {
    const double v = Number(s);
    if (!(v >= 0)) Fail(s, "expected a number >= 0" + unit + ", got " + FormatNumber(v));
    return v;
  }

  // An integer written with digits only (and a sign), in [lo, hi].
  long long Integer(const Src& s, long long lo, long long hi) const {
    const YAML::Node& n = s.node;
    if (!n.IsScalar() || n.Tag() == "!") Fail(s, "expected an integer, got " + Describe(n));
    const std::string& t = n.Scalar();
    std::size_t i = (!t.empty() && (t[0] == '+' || t[0] == '-')) ? 1 : 0;
    bool digits = i < t.size();
    for (std::size_t j = i; j < t.size(); ++j)
      if (!std::isdigit(static_cast<unsigned char>(t[j]))) digits = false;
    if (!digits) Fail(s, "expected an integer, got " + Describe(n));
    long long v = 0;
    const char* b = t.data() + (t[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(b, t.data() + t.size(), v);
    if (r.ec != std::errc() || v < lo || v > hi)
      Fail(s, (hi == std::numeric_limits<int>::max() || hi == std::numeric_limits<long>::max()
                   ? "expected an integer >= " + std::to_string(lo)
                   : "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]") +
                  ", got " + OneLine(t, 40));
    return v;
  }

  std::uint64_t Seed(const Src& s) const {
    const YAML::Node& n = s.node;
    if (!n.IsScalar() || n.Tag() == "!") Fail(s, "expected a non-negative integer, got " + Describe(n));
    const std::string& t = n.Scalar();
    std::size_t i = (!t.empty() && t[0] == '+') ? 1 : 0;
    bool digits = i < t.size();
    for (std::size_t j = i; j < t.size(); ++j)
      if (!std::isdigit(static_cast<unsigned char>(t[j]))) digits = false;
    if (!digits) Fail(s, "expected a non-negative integer, got " + Describe(n));
    std::uint64_t v = 0;
    const auto r = std::from_chars(t.data() + i, t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      Fail(s, "expected a non-negative integer below 2^64, got " + OneLine(t, 40));
    return v;
  }

  bool Bool(const Src& s) const {
    const YAML::Node& n = s.node;
    if (n.IsScalar() && n.Tag() != "!") {
      std::string t = n.Scalar();
      std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
      if (t == "true") return true;
      if (t == "false") return false;
    }
    Fail(s, "expected true or false, got " + Describe(n));
  }

  std::string String(const Src& s) const {
    if (!s.node.IsScalar()) Fail(s, "expected a string, got " + Describe(s.node));
    return s.node.Scalar();
  }

  std::string OneOf(const Src& s, const std::vector<std::string>& choices) const {
    if (s.node.IsScalar()) {
      const std::string t = s.node.Scalar();
      if (std::find(choices.begin(), choices.end(), t) != choices.end()) return t;
    }
    Fail(s, "expected one of " + JoinList(choices) + ", got " + Describe(s.node));
  }

  // ---- matrices

  // A matrix as written: a number (s I), a flat list (a diagonal) or a list of rows.
  struct Written {
    enum Kind { kScalar, kDiagonal, kFull } kind = kScalar;
    Matrix value;  // 1x1 for kScalar, n x 1 for kDiagonal, the matrix for kFull
  };

  Written ReadWritten(const Src& s) const {
    Written w;
    if (s.has_number || s.node.IsScalar() || IsRuleMap(s.node) || (s.in_generate && s.node.IsMap())) {
      w.kind = Written::kScalar;
      w.value = Matrix::Constant(1, 1, Number(s));
      return w;
    }
    if (!s.node.IsSequence())
      Fail(s, "expected a number, a list (diagonal) or a list of rows (matrix), got " + Describe(s.node));
    const YAML::Node& n = s.node;
    if (n.size() == 0) Fail(s, "expected a number, a list (diagonal) or a list of rows (matrix), got an empty list");
    const bool rows = n[0].IsSequence();
    for (std::size_t r = 0; r < n.size(); ++r) {
      Src e{n[r], Index(s.path, r), NodeLine(n[r], s.line)};
      if (n[r].IsSequence() != rows)
        Fail(e, rows ? "expected a row (a list of numbers) like row 0, got " + Describe(n[r])
                     : "expected a number like entry 0 (a flat list is a diagonal), got " + Describe(n[r]));
    }
    if (!rows) {
      w.kind = Written::kDiagonal;
      w.value.resize(static_cast<Eigen::Index>(n.size()), 1);
      for (std::size_t r = 0; r < n.size(); ++r)
        w.value(static_cast<Eigen::Index>(r), 0) = Number(Src{n[r], Index(s.path, r), NodeLine(n[r], s.line)});
      return w;
    }
    const std::size_t cols = n[0].size();
    w.kind = Written::kFull;
    w.value.resize(static_cast<Eigen::Index>(n.size()), static_cast<Eigen::Index>(cols));
    for (std::size_t r = 0; r < n.size(); ++r) {
      const std::string rpath = Index(s.path, r);
      const int rline = NodeLine(n[r], s.line);
      if (n[r].size() == 0) Fail(rline, rpath, "expected a row of numbers, got an empty list");
      if (n[r].size() != cols)
        Fail(rline, rpath, "expected " + std::to_string(cols) + " entries (as many as row 0), got " +
                               std::to_string(n[r].size()));
      for (std::size_t c = 0; c < cols; ++c)
        w.value(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            Number(Src{n[r][c], Index(rpath, c), NodeLine(n[r][c], rline)});
    }
    return w;
  }

  // A rows x cols matrix; `context` explains the size ("plant 'p1' has 2 states").
  Matrix ReadMatrix(const Src& s, Eigen::Index rows, Eigen::Index cols, const std::string& context) const {
    const Written w = ReadWritten(s);
    const std::string want = "a " + Size(rows, cols) + " matrix (" + context + ")";
    switch (w.kind) {
      case Written::kScalar:
        if (rows != cols) Fail(s, "expected " + want + " as a list of rows, got a single number");
        return w.value(0, 0) * Matrix::Identity(rows, cols);
      case Written::kDiagonal:
        if (rows != cols)
          Fail(s, "expected " + want + " as a list of rows (a flat list is a diagonal), got a flat list of " +
                      std::to_string(w.value.rows()));
        if (w.value.rows() != rows)
          Fail(s, "expected " + want + ", got a diagonal of " + std::to_string(w.value.rows()) + " entries");
        return w.value.col(0).asDiagonal();
      case Written::kFull:
        if (w.value.rows() != rows || w.value.cols() != cols)
          Fail(s, "expected " + want + ", got " + Size(w.value.rows(), w.value.cols()));
        return w.value;
    }
    return {};
  }

  // Symmetric, and positive semidefinite (or definite).
  void RequireWeight(const Src& s, const Matrix& M, bool definite, const std::string& noun) const {
    const double scale = std::max(1.0, M.norm());
    for (Eigen::Index r = 0; r < M.rows(); ++r)
      for (Eigen::Index c = r + 1; c < M.cols(); ++c)
        if (std::abs(M(r, c) - M(c, r)) > 1e-12 * scale)
          Fail(s, "expected a symmetric matrix (" + noun + "), got entry [" + std::to_string(r) + "][" +
                      std::to_string(c) + "] = " + FormatNumber(M(r, c)) + " but [" + std::to_string(c) +
                      "][" + std::to_string(r) + "] = " + FormatNumber(M(c, r)));
    const double lo = Eigen::SelfAdjointEigenSolver<Matrix>(M).eigenvalues().minCoeff();
    const std::string got = M.size() == 1 ? FormatNumber(M(0, 0)) : "smallest eigenvalue " + Short(lo);
    if (definite && !(lo > 0))
      Fail(s, std::string(M.size() == 1 ? "expected a number > 0" : "expected a positive definite matrix") +
                  " (" + noun + "), got " + got);
    if (!definite && !(lo >= -1e-12 * scale))
      Fail(s, std::string(M.size() == 1 ? "expected a number >= 0" : "expected a positive semidefinite matrix") +
                  " (" + noun + "), got " + got);
  }

  const std::string& file() const { return file_; }

  // "line N" for a global line, or "FILE:N" when it is in a base file.
  std::string LineRef(int line) const {
    return sources_ ? sources_->LineRef(line) : "line " + std::to_string(line);
  }
  // True when an InputError message already starts with one of our locations.
  bool Located(const std::string& msg) const {
    return sources_ ? sources_->Located(msg) : msg.compare(0, file_.size() + 1, file_ + ":") == 0;
  }

 private:
  std::string file_;
  const ScenarioSources* sources_;
};

// ---------------------------------------------------------------------------------------------
// Plants

class ScenarioParser {
 public:
  explicit ScenarioParser(const Loader& L) : L_(L) {}

  // `root` is the composed tree (Composer): YAML syntax and documents are checked there.
  LoadedScenario Parse(const YAML::Node& root) {
    try {
      return ParseRoot(root);
    } catch (const YAML::Exception& e) {  // should not happen: every access is checked
      L_.Fail(e.mark.line >= 0 ? e.mark.line + 1 : 0, "", "invalid YAML: " + e.msg);
    }
  }

 private:
  using MapView = Loader::MapView;

  LoadedScenario ParseRoot(const YAML::Node& root) {
    LoadedScenario out;
    out.path = L_.file();
    rl::ScenarioSpec& spec = out.spec;

    Src rs{root, "", NodeLine(root, 1)};
    if (!root.IsMap())
      L_.Fail(rs.line, "", "expected a map of scenario keys (sample_period, power_budget, plants, ...), got " +
                                Describe(root));
    const MapView top = L_.ReadMap(rs, &kTopKeys);
    root_line_ = top.line;

    if (auto s = L_.Get(top, "name")) {
      spec.name = L_.String(*s);
      if (spec.name.empty()) L_.Fail(*s, "expected a non-empty name, got an empty string");
    }
    spec.sample_period = L_.Positive(L_.Require(top, "sample_period", "the sample period Ts in s"), " (s)");
    if (auto s = L_.Get(top, "dynamics")) {
      const std::string d = L_.OneOf(*s, {"linear", "nonlinear", "linearised"});
      spec.dynamics = d == "linear"      ? rl::Dynamics::kLinear
                      : d == "nonlinear" ? rl::Dynamics::kNonlinear
                                         : rl::Dynamics::kLinearised;
      dynamics_line_ = s->line;
    }
    spec.p_max = L_.Positive(L_.Require(top, "power_budget", "p_max, the power budget per sample instant"));
    if (auto s = L_.Get(top, "seed")) spec.seed = L_.Seed(*s);

    if (auto s = L_.Get(top, "observation")) {
      static const std::vector<std::string> keys = {"state_variance", "fading_variance",
                                                    "controller_uses_observation"};
      const MapView m = L_.ReadMap(*s, &keys);
      if (auto v = L_.Get(m, "state_variance")) spec.observation_state_variance = L_.NonNegative(*v);
      if (auto v = L_.Get(m, "fading_variance")) spec.observation_fading_variance = L_.NonNegative(*v);
      if (auto v = L_.Get(m, "controller_uses_observation")) spec.controller_uses_observation = L_.Bool(*v);
    }
    if (auto s = L_.Get(top, "loss_action")) {
      spec.loss_action = L_.OneOf(*s, {"operating-point", "hold"}) == "hold" ? rl::LossAction::kHold
                                                                            : rl::LossAction::kOperatingPoint;
    }
    if (auto s = L_.Get(top, "discount")) {
      spec.discount = L_.Number(*s);
      if (!(spec.discount > 0 && spec.discount <= 1))
        L_.Fail(*s, "expected a number in (0, 1], got " + FormatNumber(spec.discount));
    }
    static const std::vector<std::string> run_keys = {"episodes", "horizon"};
    constexpr long long kIntMax = std::numeric_limits<int>::max();
    if (auto s = L_.Get(top, "train")) {
      const MapView m = L_.ReadMap(*s, &run_keys);
      if (auto v = L_.Get(m, "episodes")) spec.train_episodes = static_cast<int>(L_.Integer(*v, 1, kIntMax));
      if (auto v = L_.Get(m, "horizon")) spec.train_horizon = static_cast<int>(L_.Integer(*v, 1, kIntMax));
    }
    if (auto s = L_.Get(top, "test")) {
      const MapView m = L_.ReadMap(*s, &run_keys);
      if (auto v = L_.Get(m, "episodes")) spec.test_episodes = static_cast<int>(L_.Integer(*v, 1, kIntMax));
      if (auto v = L_.Get(m, "horizon")) spec.test_horizon = static_cast<int>(L_.Integer(*v, 1, kIntMax));
    }
    if (auto s = L_.Get(top, "integrator")) {
      static const std::vector<std::string> keys = {"method", "rtol", "atol", "max_steps"};
      const MapView m = L_.ReadMap(*s, &keys);
      auto& io = spec.integrator;
      if (auto v = L_.Get(m, "method"))
        io.method = L_.OneOf(*v, {"bdf", "adams"}) == "adams" ? plants::IntegratorOptions::Method::kAdams
                                                              : plants::IntegratorOptions::Method::kBdf;
      if (auto v = L_.Get(m, "rtol")) {
        io.rtol = L_.Number(*v);
        if (!(io.rtol > 0 && io.rtol < 1)) L_.Fail(*v, "expected a number in (0, 1), got " + FormatNumber(io.rtol));
      }
      if (auto v = L_.Get(m, "atol")) io.atol = L_.Positive(*v);
      if (auto v = L_.Get(m, "max_steps"))
        io.max_steps = static_cast<long>(L_.Integer(*v, 1, std::numeric_limits<long>::max()));
    }

    if (auto s = L_.Get(top, "plant_defaults")) {
      defaults_ = L_.ReadMap(*s, &kPerPlantKeys,
                             " (name, model and model parameters belong in each plant entry)");
      has_defaults_ = true;
    }

    const Src plants = L_.Require(top, "plants", "the list of plants");
    if (!plants.node.IsSequence()) L_.Fail(plants, "expected a list of plants, got " + Describe(plants.node));
    if (plants.node.size() == 0) L_.Fail(plants, "expected at least one plant, got an empty list");
    for (std::size_t k = 0; k < plants.node.size(); ++k) {
      Src item{plants.node[k], Index("plants", k), 0};
      item.line = item.node.IsNull() ? plants.line : NodeLine(item.node, plants.line);
      ParsePlantItem(item, spec, out);
    }

    // Backstop: everything rl::ScenarioSpec::Validate checks has been checked above with its
    // line; should it still object, say where as well as we can.
    try {
      spec.Validate();
    } catch (const InputError& e) {
      L_.Fail(LineForMessage(top, out, e.what()), PathForMessage(out, e.what()), e.what());
    }
    return out;
  }

  std::string PlantNameIn(const LoadedScenario& out, const std::string& msg) const {
    std::string best;
    for (const auto& [name, line] : out.plant_line)
      if (msg.find("plant '" + name + "'") != std::string::npos && name.size() > best.size()) best = name;
    return best;
  }
  int LineForMessage(const MapView& top, const LoadedScenario& out, const std::string& msg) const {
    const std::string name = PlantNameIn(out, msg);
    if (!name.empty()) return out.plant_line.at(name);
    for (const Entry& e : top.entries)
      if (msg.compare(0, e.key.size(), e.key) == 0) return e.key_line;
    return root_line_;
  }
  std::string PathForMessage(const LoadedScenario& out, const std::string& msg) const {
    const std::string name = PlantNameIn(out, msg);
    if (!name.empty()) return plant_path_.at(name);
    return "";
  }

  // One entry of the plants list: a plant, or {generate: {...}}.
  void ParsePlantItem(const Src& item, rl::ScenarioSpec& spec, LoadedScenario& out) {
    if (!item.node.IsMap())
      L_.Fail(item, "expected a plant (a map with name, model, ...) or a generate entry, got " + Describe(item.node));
    bool is_generate = false;
    for (auto it = item.node.begin(); it != item.node.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == "generate") is_generate = true;
    if (!is_generate) {
      const MapView entry = L_.ReadMap(item, nullptr);
      AddPlant(entry, item, Gen{}, spec, out);
      return;
    }
    const MapView wrapper = L_.ReadMap(item, nullptr);
    for (const Entry& e : wrapper.entries)
      if (e.key != "generate")
        L_.Fail(e.key_line, Join(item.path, e.key),
                "unknown key '" + OneLine(e.key, 40) + "' next to generate: a generate entry has only the key "
                "generate, put '" + OneLine(e.key, 40) + "' inside it");
    const Src body = L_.ValueOf(wrapper, *wrapper.Find("generate"));
    if (!body.node.IsMap())
      L_.Fail(body, "expected a map with count, name, model and plant keys, got " + Describe(body.node));
    const MapView gen = L_.ReadMap(body, nullptr);
    const Src count_src = L_.Require(gen, "count", "how many plants to generate");
    constexpr long long kMaxCount = 100000;
    const int count = static_cast<int>(L_.Integer(count_src, 1, kMaxCount));
    for (int i = 0; i < count; ++i) AddPlant(gen, item, Gen{true, i, count}, spec, out);
  }

  // Resolves one plant from its entry (a plant map, or a generate map for plant g.index).
  void AddPlant(const MapView& entry, const Src& item, const Gen& g, rl::ScenarioSpec& spec, LoadedScenario& out) {
    // Name.
    const Src name_src = L_.Require(entry, "name", g.active ? "a name pattern such as \"p{i}\"" : "the plant's name");
    const Src picked = L_.Pick(name_src, g);
    if (picked.has_number) L_.Fail(name_src, "expected a string or {list: [names]}, got " + Describe(name_src.node));
    std::string name = L_.String(picked);
    if (name.empty()) L_.Fail(picked, "expected a non-empty name, got an empty string");
    if (g.active && !IsRuleMap(name_src.node)) {
      const std::string pattern = name;
      if (g.count > 1 && pattern.find("{i}") == std::string::npos)
        L_.Fail(name_src, "expected a name containing {i} (count is " + std::to_string(g.count) + "), got '" +
                              OneLine(pattern, 40) + "'");
      name.clear();
      for (std::size_t p = 0; p < pattern.size();) {
        if (pattern.compare(p, 3, "{i}") == 0) {
          name += std::to_string(g.index + 1);
          p += 3;
        } else {
          name += pattern[p++];
        }
      }
    }
    if (const auto it = plant_path_.find(name); it != plant_path_.end())
      L_.Fail(picked, "expected a unique plant name, got '" + OneLine(name, 40) + "' again (first used by " +
                            it->second + " at " + L_.LineRef(out.plant_line.at(name)) + ")");

    // Model and its parameters.
    const Src model_src = L_.Require(entry, "model", "one of " + JoinList(kModels));
    const std::string model = L_.OneOf(model_src, kModels);
    std::vector<std::string> allowed = {"name", "model"};
    if (g.active) allowed.insert(allowed.begin(), "count");
    const std::vector<std::string> params = ModelParameters(model);
    allowed.insert(allowed.end(), params.begin(), params.end());
    allowed.insert(allowed.end(), kPerPlantKeys.begin(), kPerPlantKeys.end());
    for (const Entry& e : entry.entries)
      if (std::find(allowed.begin(), allowed.end(), e.key) == allowed.end()) {
        const bool other_model = e.key == "alpha" || e.key == "beta" || e.key == "Ac" || e.key == "Bc" ||
                                 e.key == "g" || e.key == "length" || e.key == "mass" || e.key == "damping" ||
                                 e.key == "cart_mass" || e.key == "pole_mass" || e.key == "half_length" ||
                                 e.key == "states" || e.key == "inputs" || e.key == "params" || e.key == "f" ||
                                 e.key == "jacobian" || e.key == "operating_point";
        L_.Fail(e.key_line, Join(entry.path, e.key),
                "unknown key '" + OneLine(e.key, 40) + "'" +
                    (other_model ? " for model " + model + " (its parameters: " + JoinList(params) + ")"
                                 : ", expected one of " + JoinList(allowed)));
      }

    auto param = [&](const std::string& key) -> std::optional<Src> {
      auto s = L_.Get(entry, key);
      if (s) return L_.Pick(*s, g);
      return std::nullopt;
    };
    std::shared_ptr<const plants::Plant> plant;
    try {
      if (model == "scalar") {
        const auto alpha = param("alpha");
        if (!alpha) L_.Fail(entry.line, Join(entry.path, "alpha"), "missing required key 'alpha' (dx/dt = alpha x + beta u, 1/s)");
        const double a = L_.Number(*alpha);
        const auto beta = param("beta");
        const double b = beta ? L_.Number(*beta) : 1.0;
        plant = std::make_shared<plants::ScalarPlant>(a, b);
      } else if (model == "linear") {
        const auto ac = param("Ac");
        if (!ac) L_.Fail(entry.line, Join(entry.path, "Ac"), "missing required key 'Ac' (n x n, list of rows)");
        const auto bc = param("Bc");
        if (!bc) L_.Fail(entry.line, Join(entry.path, "Bc"), "missing required key 'Bc' (n x q, list of rows)");
        const Matrix Ac = FullMatrix(*ac, "e.g. [[0, 1], [2, 0]]");
        if (Ac.rows() != Ac.cols()) L_.Fail(*ac, "expected a square matrix, got " + Size(Ac.rows(), Ac.cols()));
        const Matrix Bc = FullMatrix(*bc, "e.g. [[0], [1]]");
        if (Bc.rows() != Ac.rows())
          L_.Fail(*bc, "expected " + std::to_string(Ac.rows()) + " rows (as many as Ac), got " + std::to_string(Bc.rows()));
        plant = std::make_shared<plants::LinearPlant>(Ac, Bc);
      } else if (model == "pendulum") {
        plants::PendulumParams p;
        if (auto s = param("g")) p.g = L_.Number(*s);
        if (auto s = param("length")) p.length = L_.Positive(*s, " (m)");
        if (auto s = param("mass")) p.mass = L_.Positive(*s, " (kg)");
        if (auto s = param("damping")) p.damping = L_.NonNegative(*s, " (N m s/rad)");
        plant = std::make_shared<plants::PendulumPlant>(p);
      } else if (model == "expression") {
        plant = ExpressionPlantOf(entry, g, name);
      } else {
        plants::CartPoleParams p;
        if (auto s = param("g")) p.g = L_.Number(*s);
        if (auto s = param("cart_mass")) p.cart_mass = L_.Positive(*s, " (kg)");
        if (auto s = param("pole_mass")) p.pole_mass = L_.Positive(*s, " (kg)");
        if (auto s = param("half_length")) p.half_length = L_.Positive(*s, " (m)");
        plant = std::make_shared<plants::CartPolePlant>(p);
      }
    } catch (const InputError& e) {
      const std::string msg = e.what();
      if (L_.Located(msg)) throw;  // ours, already located
      L_.Fail(model_src.line, entry.path, msg);
    }

    if (spec.dynamics == rl::Dynamics::kLinear && !plant->is_linear() && model == "expression")
      L_.Fail(model_src, "expected a linear model because dynamics is linear" +
                             (dynamics_line_ ? " (" + L_.LineRef(dynamics_line_) + ")" : std::string(" (the default)")) +
                             ", got expressions f that are not affine in the states and inputs; use dynamics: "
                             "nonlinear or linearised");
    if (spec.dynamics == rl::Dynamics::kLinear && !plant->is_linear())
      L_.Fail(model_src, "expected a linear model (scalar or linear) because dynamics is linear" +
                             (dynamics_line_ ? " (" + L_.LineRef(dynamics_line_) + ")" : std::string(" (the default)")) +
                             ", got '" + model + "'; use dynamics: nonlinear or linearised");

    // Per-plant keys.
    rl::PlantSpec ps;
    ps.name = name;
    ps.plant = plant;
    const int n = plant->state_dim(), q = plant->input_dim();
    const std::string ctx_n = "plant '" + name + "' has " + std::to_string(n) + (n == 1 ? " state" : " states");
    const std::string ctx_q = "plant '" + name + "' has " + std::to_string(q) + (q == 1 ? " input" : " inputs");
    const std::string ctx_k = "q x n: plant '" + name + "' has " + std::to_string(q) + (q == 1 ? " input" : " inputs") +
                              " and " + std::to_string(n) + (n == 1 ? " state" : " states");

    // Finds a per-plant key on the plant, else in plant_defaults.
    auto lookup = [&](const std::string& key) -> std::optional<Src> {
      if (auto s = L_.Get(entry, key)) return L_.Pick(*s, g);
      if (has_defaults_) return L_.Get(defaults_, key);
      return std::nullopt;
    };
    auto square = [&](const std::string& key, const std::string& noun, bool definite) -> Matrix {
      const auto s = lookup(key);
      if (!s) return Matrix::Identity(n, n);
      const Matrix M = L_.ReadMatrix(*s, n, n, ctx_n);
      L_.RequireWeight(*s, M, definite, noun);
      return M;
    };
    ps.process_noise = square("process_noise", "a covariance", false);
    ps.initial_covariance = square("initial_state", "a covariance", false);
    ps.cost_Q = square("cost", "a weight", false);
    if (const auto s = lookup("fading_rate")) ps.fading_rate = L_.Positive(*s, " (the rate lambda of h ~ Exp(lambda))");

    // Controller: {Q, R} (LQR weights) or {K} (a given gain). Q and R are looked up one by one:
    // the plant's own, else plant_defaults', else I. A K on the plant wins; a K in plant_defaults
    // applies to plants whose controller gives neither Q nor R.
    static const std::vector<std::string> ctrl_keys = {"Q", "R", "K"};
    auto controller = [&](const MapView& where, const Gen& gg) -> std::optional<MapView> {
      auto s = L_.Get(where, "controller");
      if (!s) return std::nullopt;
      const Src c = L_.Pick(*s, gg);
      MapView m = L_.ReadMap(c, &ctrl_keys, " (Q and R for an LQR gain, or K alone)");
      if (m.Find("K") && (m.Find("Q") || m.Find("R")))
        L_.Fail(m.Find("K")->key_line, Join(m.path, "K"),
                "expected either K (a given gain) or Q and R (LQR weights), got K together with " +
                    std::string(m.Find("Q") ? "Q" : "R"));
      return m;
    };
    const std::optional<MapView> own = controller(entry, g);
    const std::optional<MapView> def = has_defaults_ ? controller(defaults_, Gen{}) : std::nullopt;
    auto ctrl_get = [&](const std::optional<MapView>& m, const std::string& key, const Gen& gg) -> std::optional<Src> {
      if (!m) return std::nullopt;
      auto s = L_.Get(*m, key);
      if (s) return L_.Pick(*s, gg);
      return std::nullopt;
    };
    std::optional<Src> k_src = ctrl_get(own, "K", g);
    const bool own_lqr = own && (own->Find("Q") || own->Find("R"));
    if (!k_src && !own_lqr) k_src = ctrl_get(def, "K", Gen{});
    if (k_src) {
      ps.K = L_.ReadMatrix(*k_src, q, n, ctx_k);
      ps.controller_Q = Matrix::Identity(n, n);  // unused with a given K
      ps.controller_R = Matrix::Identity(q, q);
    } else {
      std::optional<Src> qs = ctrl_get(own, "Q", g), rs = ctrl_get(own, "R", g);
      if (!qs) qs = ctrl_get(def, "Q", Gen{});
      if (!rs) rs = ctrl_get(def, "R", Gen{});
      ps.controller_Q = Matrix::Identity(n, n);
      ps.controller_R = Matrix::Identity(q, q);
      if (qs) {
        ps.controller_Q = L_.ReadMatrix(*qs, n, n, ctx_n);
        L_.RequireWeight(*qs, ps.controller_Q, false, "the LQR state weight");
      }
      if (rs) {
        ps.controller_R = L_.ReadMatrix(*rs, q, q, ctx_q);
        L_.RequireWeight(*rs, ps.controller_R, true, "the LQR input weight");
      }
    }

    try {
      ps.Validate();
    } catch (const InputError& e) {
      L_.Fail(item.line, entry.path, e.what());
    }
    plant_path_[name] = item.path;
    out.plant_line[name] = item.line;
    spec.plants.push_back(std::move(ps));
  }

  // model: expression. The YAML shapes are checked here; names, counts, syntax and values by
  // plants::ExpressionPlant, whose ExpressionError says which entry, so that it is reported at
  // that entry's line and key path.
  std::shared_ptr<const plants::Plant> ExpressionPlantOf(const MapView& entry, const Gen& g, const std::string& name) {
    plants::ExpressionModel m;
    struct Field {
      std::optional<Src> src;                 // the key's value
      std::vector<Src> items;                 // its entries (list items, map values)
      std::vector<std::vector<Src>> cells;    // entries of rows (Jacobian)
    };
    std::map<std::string, Field> where;
    auto item_of = [&](const Src& list, std::size_t i) {
      Src s{list.node[i], Index(list.path, i), 0};
      s.line = s.node.IsNull() ? list.line : NodeLine(s.node, list.line);
      return s;
    };
    auto list = [&](const Src& s, const std::string& what) {
      if (!s.node.IsSequence()) L_.Fail(s, "expected a list of " + what + ", got " + Describe(s.node));
    };
    // A list of names or expressions: scalars (numbers are expressions too).
    auto texts = [&](const Src& s, const std::string& what, std::vector<Src>& items) {
      list(s, what);
      std::vector<std::string> out;
      for (std::size_t i = 0; i < s.node.size(); ++i) {
        const Src it = item_of(s, i);
        if (!it.node.IsScalar()) L_.Fail(it, "expected a string, got " + Describe(it.node));
        out.push_back(it.node.Scalar());
        items.push_back(it);
      }
      return out;
    };
    auto numbers = [&](const Src& s, Field& fld) {
      list(s, "numbers");
      Vector v(static_cast<Eigen::Index>(s.node.size()));
      for (std::size_t i = 0; i < s.node.size(); ++i) {
        const Src it = item_of(s, i);
        v[static_cast<Eigen::Index>(i)] = L_.Number(it);
        fld.items.push_back(it);
      }
      return v;
    };

    const Src states = L_.Require(entry, "states", "the list of state names, e.g. [theta, omega]");
    where["states"].src = states;
    m.states = texts(states, "state names", where["states"].items);
    const Src inputs = L_.Require(entry, "inputs", "the list of input names, e.g. [torque]");
    where["inputs"].src = inputs;
    m.inputs = texts(inputs, "input names", where["inputs"].items);
    if (auto s = L_.Get(entry, "params")) {
      where["params"].src = *s;
      if (!s->node.IsNull()) {
        const MapView pm = L_.ReadMap(*s, nullptr);
        for (const Entry& e : pm.entries) {
          const Src v = L_.Pick(L_.ValueOf(pm, e), g);
          m.params.emplace_back(e.key, L_.Number(v));
          Src key = v;
          key.line = e.key_line;
          key.path = Join(s->path, e.key);
          where["params"].items.push_back(key);
        }
      }
    }
    const Src f = L_.Require(entry, "f", "one expression per state, dx/dt = f(states, inputs, params)");
    where["f"].src = f;
    m.f = texts(f, "expressions (one per state)", where["f"].items);
    if (f.node.size() == 0) L_.Fail(f, "expected one expression per state, got an empty list");
    if (auto s = L_.Get(entry, "jacobian")) {
      where["jacobian"].src = *s;
      static const std::vector<std::string> keys = {"dfdx", "dfdu"};
      const MapView jm = L_.ReadMap(*s, &keys, " (dfdx: n x n and dfdu: n x q lists of rows of expressions)");
      for (const std::string& key : keys) {
        const std::optional<Src> js = L_.Get(jm, key);
        if (!js) L_.Fail(jm.line, Join(jm.path, key), "missing required key '" + key + "' (both dfdx and dfdu are needed)");
        Field& fld = where["jacobian." + key];
        fld.src = *js;
        list(*js, "rows of expressions");
        if (js->node.size() == 0) L_.Fail(*js, "expected one row per state, got an empty list");
        auto& J = key == "dfdx" ? m.dfdx : m.dfdu;
        for (std::size_t r = 0; r < js->node.size(); ++r) {
          const Src row = item_of(*js, r);
          fld.items.push_back(row);
          fld.cells.emplace_back();
          J.push_back(texts(row, "expressions (a row of the Jacobian)", fld.cells.back()));
        }
      }
    }
    if (auto s = L_.Get(entry, "operating_point")) {
      where["operating_point"].src = *s;
      static const std::vector<std::string> keys = {"x", "u"};
      const MapView om = L_.ReadMap(*s, &keys, " (x: the states x*, u: the inputs u*)");
      if (auto x = L_.Get(om, "x")) {
        where["operating_point.x"].src = *x;
        m.x_op = numbers(*x, where["operating_point.x"]);
      }
      if (auto u = L_.Get(om, "u")) {
        where["operating_point.u"].src = *u;
        m.u_op = numbers(*u, where["operating_point.u"]);
      }
    }

    try {
      return std::make_shared<plants::ExpressionPlant>(std::move(m), name);
    } catch (const plants::ExpressionError& e) {
      // The most precise place we have: the cell, the item, the field, else the plant entry.
      Src at;
      at.line = entry.line;
      at.path = Join(entry.path, e.field());
      const auto it = where.find(e.field());
      if (it == where.end() && e.field().rfind("operating_point", 0) == 0) {
        if (const auto op = where.find("operating_point"); op != where.end() && op->second.src) at = *op->second.src;
      } else if (it != where.end() && it->second.src) {
        const Field& fld = it->second;
        at = *fld.src;
        const std::size_t r = static_cast<std::size_t>(e.row()), c = static_cast<std::size_t>(e.col());
        if (e.row() >= 0 && !fld.cells.empty() && r < fld.cells.size() && e.col() >= 0 && c < fld.cells[r].size())
          at = fld.cells[r][c];
        else if (e.row() >= 0 && r < fld.items.size())
          at = fld.items[r];
      }
      L_.Fail(at, e.what());
    }
  }

  Matrix FullMatrix(const Src& s, const std::string& example) const {
    const Loader::Written w = L_.ReadWritten(s);
    if (w.kind != Loader::Written::kFull)
      L_.Fail(s, "expected a matrix as a list of rows (" + example + "), got " +
                     (w.kind == Loader::Written::kScalar ? "a single number" : "a flat list"));
    return w.value;
  }

  const Loader& L_;
  MapView defaults_;
  bool has_defaults_ = false;
  int root_line_ = 1;
  int dynamics_line_ = 0;
  std::map<std::string, std::string> plant_path_;  // plant name -> "plants[k]"
};

// ---------------------------------------------------------------------------------------------
// Emitting

void EmitMatrix(YAML::Emitter& out, const Matrix& M) {
  out << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    out << YAML::Flow << YAML::BeginSeq;
    for (Eigen::Index c = 0; c < M.cols(); ++c) out << FormatNumber(M(r, c));
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
}

void EmitNumber(YAML::Emitter& out, const char* key, double v) {
  out << YAML::Key << key << YAML::Value << FormatNumber(v);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

namespace {

// ---------------------------------------------------------------------------------------------
// Composition: base files and --set overrides, merged into one tree before it is parsed.

std::string Canonical(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(path, ec);
  return ec ? std::filesystem::path(path).lexically_normal().string() : p.string();
}

// One step of an override's key path: a map key, or an index into a list.
struct PathStep {
  std::string key;
  bool is_index = false;
  std::size_t index = 0;
};

[[noreturn]] void FailOverride(const std::string& text, const std::string& path, const std::string& what) {
  throw InputError(OneLine("--set " + text + ": " + (path.empty() ? "" : path + ": ") + what, 300));
}

// "plants[2].alpha" (or "plants.2.alpha") -> plants, [2], alpha.
std::vector<PathStep> ParseKeyPath(const std::string& text, const std::string& key) {
  const std::string usage = "expected KEY.PATH=VALUE with keys separated by '.' and list indices as [k], e.g. "
                            "power_budget=8 or plants[2].alpha=1.5, got ";
  std::vector<PathStep> steps;
  std::size_t i = 0;
  while (true) {
    // A key, or a bare index ("plants.2").
    std::size_t j = i;
    while (j < key.size() && (std::isalnum(static_cast<unsigned char>(key[j])) || key[j] == '_' || key[j] == '-')) ++j;
    const std::string name = key.substr(i, j - i);
    if (name.empty()) FailOverride(text, "", usage + "'" + OneLine(key, 80) + "'");
    PathStep step;
    if (std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isdigit(c); })) {
      step.is_index = true;
      step.index = static_cast<std::size_t>(std::stoull(name.substr(0, 9)));
    } else if (!std::isalpha(static_cast<unsigned char>(name[0])) && name[0] != '_') {
      FailOverride(text, "", usage + "'" + OneLine(key, 80) + "' (a key starts with a letter)");
    } else {
      step.key = name;
    }
    steps.push_back(step);
    i = j;
    while (i < key.size() && key[i] == '[') {
      std::size_t k = i + 1;
      while (k < key.size() && std::isdigit(static_cast<unsigned char>(key[k]))) ++k;
      if (k == i + 1 || k >= key.size() || key[k] != ']' || k - i - 1 > 9)
        FailOverride(text, "", usage + "'" + OneLine(key, 80) + "' (an index is [k] with k a non-negative integer)");
      PathStep idx;
      idx.is_index = true;
      idx.index = static_cast<std::size_t>(std::stoull(key.substr(i + 1, k - i - 1)));
      steps.push_back(idx);
      i = k + 1;
    }
    if (i == key.size()) break;
    if (key[i] != '.') FailOverride(text, "", usage + "'" + OneLine(key, 80) + "'");
    ++i;
  }
  return steps;
}

std::string StepPath(const std::vector<PathStep>& steps, std::size_t n) {
  std::string p;
  for (std::size_t k = 0; k < n; ++k)
    p = steps[k].is_index ? Index(p, steps[k].index) : Join(p, steps[k].key);
  return p;
}

// Counts the documents of a YAML stream and where the second one starts, without building nodes.
class DocumentCounter : public YAML::EventHandler {
 public:
  int documents = 0;
  int second_line = 0;  ///< 1-based line of the second document's start
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents == 2) second_line = mark.line + 1;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

class Composer {
 public:
  explicit Composer(ScenarioSources& sources) : S_(sources) {}

  // The tree of `path` (whose text is `text`) with its base files merged under it. `chain` holds
  // the files being loaded (canonical, outermost first) to find cycles; `names` the same as named.
  YAML::Node File(const std::string& path, const std::string& text, std::vector<std::string>& chain,
                  std::vector<std::string>& names) {
    const int src = S_.Add(path, false, text);
    const Loader L(path, &S_);
    // Documents are counted with a bare event parser, stopping at the second: yaml-cpp 0.7's
    // LoadAll never returns on some malformed flow text (found by the fuzzer, e.g. "   , [0]]").
    YAML::Node root;
    int second_document_line = 0;
    try {
      root = YAML::Load(text);
      std::istringstream in(text);
      YAML::Parser parser(in);
      DocumentCounter counter;
      for (int n = 0; n < 2 && parser.HandleNextDocument(counter); ++n) {
      }
      if (counter.documents > 1) second_document_line = counter.second_line;
    } catch (const YAML::ParserException& e) {
      L.Fail(S_.GlobalLine(src, e.mark.line >= 0 ? e.mark.line + 1 : 0), "", "invalid YAML: " + e.msg);
    }
    if (!root.IsDefined() || root.IsNull()) {
      // yaml-cpp reads some malformed text (e.g. "   , [0]]") as an empty document.
      int content_line = 0, n = 0;
      std::istringstream lines(text);
      for (std::string l; content_line == 0 && std::getline(lines, l);) {
        ++n;
        const auto first = l.find_first_not_of(" \t\r");
        if (first != std::string::npos && l[first] != '#' && l.compare(first, 3, "---") != 0) content_line = n;
      }
      L.Fail(S_.GlobalLine(src, content_line > 0 ? content_line : 1), "",
             content_line > 0 ? "expected a map of scenario keys (sample_period, power_budget, plants, ...), got text "
                                "that is not valid YAML"
                              : "expected a map of scenario keys (sample_period, power_budget, plants, ...), got an "
                                "empty file");
    }
    S_.Register(root, src);
    if (second_document_line > 0)
      L.Fail(S_.GlobalLine(src, second_document_line), "", "expected one YAML document, got more than one");
    if (!root.IsMap()) return root;  // the parser says what is wrong with it

    // base: FILE, at most once.
    YAML::Node base_key, base_value;
    bool has_base = false;
    YAML::Node rest(YAML::NodeType::Map);
    for (auto it = root.begin(); it != root.end(); ++it) {
      if (it->first.IsScalar() && it->first.Scalar() == "base") {
        if (has_base)
          L.Fail(Line(it->first, 0), "base",
                 "expected each key once, got 'base' again (first at " + S_.LineRef(Line(base_key, 0)) + ")");
        has_base = true;
        base_key = it->first;
        base_value = it->second;
      } else {
        rest.force_insert(it->first, it->second);
      }
    }
    if (!has_base) return root;
    const int line = Line(base_key, S_.GlobalLine(src, 1));
    if (!base_value.IsScalar() || base_value.Scalar().empty())
      L.Fail(line, "base", "expected the path of a scenario file (relative to this file), got " + Describe(base_value));
    const std::string written = base_value.Scalar();
    std::filesystem::path resolved(written);
    if (resolved.is_relative()) resolved = std::filesystem::path(path).parent_path() / resolved;
    const std::string base_path = resolved.lexically_normal().string();
    const std::optional<std::string> base_text = TryReadTextFile(base_path);
    if (!base_text)
      L.Fail(line, "base", "cannot open '" + written + "' (" + base_path + "): " + std::strerror(errno));
    const std::string canon = Canonical(base_path);
    for (std::size_t k = 0; k < chain.size(); ++k)
      if (chain[k] == canon) {
        std::string cycle;
        for (std::size_t j = k; j < names.size(); ++j) cycle += names[j] + " -> ";
        L.Fail(line, "base", "expected base files that do not include each other, got the cycle " + cycle + base_path);
      }
    chain.push_back(canon);
    names.push_back(base_path);
    const YAML::Node base = File(base_path, *base_text, chain, names);
    chain.pop_back();
    names.pop_back();
    if (!base.IsMap())
      Loader(base_path, &S_).Fail(Line(base, S_.GlobalLine(src + 1, 1)), "",
                                  "expected a map of scenario keys (sample_period, power_budget, plants, ...), got " +
                                      Describe(base));
    return Merge(base, rest);
  }

  // Applies one override "KEY.PATH=VALUE" to `root`; returns the new root.
  YAML::Node Override(const YAML::Node& root, const std::string& text) {
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0)
      FailOverride(text, "", "expected KEY.PATH=VALUE, e.g. power_budget=8 or plants[2].alpha=1.5, got " +
                                 std::string(eq == 0 ? "no key before '='" : "no '='"));
    const std::string key = text.substr(0, eq), value_text = text.substr(eq + 1);
    const std::vector<PathStep> steps = ParseKeyPath(text, key);
    const int src = S_.Add("--set " + text, true, value_text);
    YAML::Node value;
    try {
      value = YAML::Load(value_text);
    } catch (const YAML::ParserException& e) {
      FailOverride(text, key, "invalid YAML value: " + e.msg);
    }
    S_.Register(value, src);
    return Apply(root, text, steps, 0, value, src);
  }

 private:
  int Line(const YAML::Node& n, int fallback) const {
    const int l = S_.GlobalLine(n);
    return l > 0 ? l : fallback;
  }

  // Maps merge key by key (recursively when both sides are maps), the child's key and value
  // winning; anything else in `child` replaces what `base` has. Key order: base's, then new keys.
  static YAML::Node Merge(const YAML::Node& base, const YAML::Node& child) {
    YAML::Node out(YAML::NodeType::Map);
    std::vector<bool> used(child.size(), false);
    auto find_child = [&](const std::string& key) -> std::size_t {
      std::size_t k = 0;
      for (auto it = child.begin(); it != child.end(); ++it, ++k)
        if (!used[k] && it->first.IsScalar() && it->first.Scalar() == key) return k;
      return child.size();
    };
    std::vector<std::pair<YAML::Node, YAML::Node>> kids;
    for (auto it = child.begin(); it != child.end(); ++it) kids.emplace_back(it->first, it->second);
    std::vector<bool> seen_base;
    std::vector<std::string> merged_keys;
    for (auto it = base.begin(); it != base.end(); ++it) {
      const bool scalar_key = it->first.IsScalar();
      const std::string key = scalar_key ? it->first.Scalar() : "";
      // Only the first occurrence of a key in base is merged; repeats stay for the parser to report.
      const bool repeat = scalar_key && std::find(merged_keys.begin(), merged_keys.end(), key) != merged_keys.end();
      const std::size_t k = scalar_key && !repeat ? find_child(key) : child.size();
      if (scalar_key) merged_keys.push_back(key);
      if (k == child.size()) {
        out.force_insert(it->first, it->second);
        continue;
      }
      used[k] = true;
      const auto& [ck, cv] = kids[k];
      if (it->second.IsMap() && cv.IsMap()) out.force_insert(ck, Merge(it->second, cv));
      else out.force_insert(ck, cv);
    }
    for (std::size_t k = 0; k < kids.size(); ++k)
      if (!used[k]) out.force_insert(kids[k].first, kids[k].second);
    return out;
  }

  // An empty list or map that counts as written by the override: messages about the entry it
  // rebuilds (e.g. an unstabilisable plant whose beta the override set) name the --set.
  YAML::Node Container(const char* text, int src) {
    YAML::Node c = YAML::Load(text);
    S_.Register(c, src);
    return c;
  }

  YAML::Node KeyNode(const std::string& key, int src) {
    YAML::Node k = YAML::Load(key);
    S_.Register(k, src);
    return k;
  }

  // A copy of `node` with the value at steps[i..] replaced by `value` (containers on the way are
  // rebuilt, their other entries shared, and located at the override). Missing map keys are added, so the validator names a
  // wrong key as an unknown key of the override.
  YAML::Node Apply(const YAML::Node& node, const std::string& text, const std::vector<PathStep>& steps, std::size_t i,
                   const YAML::Node& value, int src) {
    if (i == steps.size()) return value;
    const PathStep& step = steps[i];
    const std::string here = StepPath(steps, i);
    if (step.is_index) {
      if (!node.IsSequence())
        FailOverride(text, here.empty() ? "(top level)" : here,
                     "expected a list to index with [" + std::to_string(step.index) + "], got " + Describe(node));
      if (step.index >= node.size())
        FailOverride(text, here,
                     "expected an index below " + std::to_string(node.size()) + " (the list has " +
                         std::to_string(node.size()) + (node.size() == 1 ? " entry" : " entries") + "), got " +
                         std::to_string(step.index));
      YAML::Node out = Container("[]", src);
      std::size_t k = 0;
      for (auto it = node.begin(); it != node.end(); ++it, ++k)
        out.push_back(k == step.index ? Apply(*it, text, steps, i + 1, value, src) : YAML::Node(*it));
      return out;
    }
    if (node.IsDefined() && !node.IsNull() && !node.IsMap())
      FailOverride(text, here.empty() ? "(top level)" : here,
                   "expected a map to look up '" + step.key + "' in, got " + Describe(node));
    YAML::Node out = Container("{}", src);
    bool found = false;
    if (node.IsMap()) {
      for (auto it = node.begin(); it != node.end(); ++it) {
        if (!found && it->first.IsScalar() && it->first.Scalar() == step.key) {
          found = true;
          // The last key is the override's own, so messages about its value name the --set.
          const YAML::Node k = i + 1 == steps.size() ? KeyNode(step.key, src) : YAML::Node(it->first);
          out.force_insert(k, Apply(it->second, text, steps, i + 1, value, src));
        } else {
          out.force_insert(it->first, it->second);
        }
      }
    }
    if (!found) out.force_insert(KeyNode(step.key, src), Apply(YAML::Node(), text, steps, i + 1, value, src));
    return out;
  }

  ScenarioSources& S_;
};

}  // namespace

void CheckOverrideSyntax(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    FailOverride(text, "", "expected KEY.PATH=VALUE, e.g. power_budget=8 or plants[2].alpha=1.5, got " +
                               std::string(eq == 0 ? "no key before '='" : "no '='"));
  ParseKeyPath(text, text.substr(0, eq));
  try {
    YAML::Load(text.substr(eq + 1));
  } catch (const YAML::ParserException& e) {
    FailOverride(text, text.substr(0, eq), "invalid YAML value: " + e.msg);
  }
}

LoadedScenario ParseScenario(const std::string& text, const std::string& path,
                             const std::vector<std::string>& overrides) {
  auto sources = std::make_shared<ScenarioSources>();
  Composer composer(*sources);
  std::vector<std::string> chain = {Canonical(path)}, names = {path};
  YAML::Node root = composer.File(path, text, chain, names);
  if (root.IsMap())  // otherwise the parser reports the file itself
    for (const std::string& o : overrides) root = composer.Override(root, o);

  const ActiveSources active(sources.get());
  const Loader loader(path, sources.get());
  ScenarioParser parser(loader);
  LoadedScenario out = parser.Parse(root);
  out.overrides = overrides;
  out.tree = root;
  for (auto& [name, line] : out.plant_line) {
    out.plant_where[name] = sources->Where(line);
    line = sources->LocalLine(line);
  }
  out.sources = std::move(sources);
  return out;
}

LoadedScenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) CheckOverrideSyntax(o);  // before touching any file
  const std::optional<std::string> text = TryReadTextFile(path);
  if (!text) throw InputError(OneLine(path + ": cannot open: " + std::strerror(errno)));
  return ParseScenario(*text, path, overrides);
}

LoadedScenario LoadScenario(const std::string& path) { return LoadScenario(path, {}); }

std::string LocateNode(const LoadedScenario& scenario, const YAML::Node& node) {
  if (!scenario.sources) return scenario.path;
  const int line = scenario.sources->GlobalLine(node);
  return line > 0 ? scenario.sources->Where(line) : scenario.path;
}

namespace {

// "FILE:LINE: plants[k]: " for the plant a message of rl::System names, "FILE: " otherwise.
std::string LocatePlantMessage(const LoadedScenario& sc, const std::string& msg) {
  const rl::ScenarioSpec& spec = sc.spec;
  std::size_t best = spec.plants.size();
  for (std::size_t j = 0; j < spec.plants.size(); ++j) {
    const std::string& name = spec.plants[j].name;
    if (msg.find("plant '" + name + "'") != std::string::npos &&
        (best == spec.plants.size() || name.size() > spec.plants[best].name.size()))
      best = j;
  }
  if (best == spec.plants.size()) return sc.path + ": " + msg;
  // Where each plant's entry was written: "FILE:LINE" (also of a base file) or "--set ...".
  const auto where_of = [&](std::size_t j) -> std::string {
    const std::string& name = spec.plants[j].name;
    if (const auto it = sc.plant_where.find(name); it != sc.plant_where.end()) return it->second;
    const auto it = sc.plant_line.find(name);
    return it == sc.plant_line.end() || it->second <= 0 ? "" : sc.path + ":" + std::to_string(it->second);
  };
  const std::string where = where_of(best);
  if (where.empty()) return sc.path + ": plant '" + spec.plants[best].name + "': " + msg;
  // The entry index: plants of one generate entry share its line, entries follow file order.
  int entry = 0;
  for (std::size_t j = 1; j <= best; ++j)
    if (where_of(j) != where_of(j - 1)) ++entry;
  return where + ": plants[" + std::to_string(entry) + "]: " + msg;
}

}  // namespace

rl::System BuildSystem(const LoadedScenario& scenario) {
  try {
    return rl::System(scenario.spec);
  } catch (const InputError& e) {
    throw InputError(OneLine(LocatePlantMessage(scenario, e.what())));
  } catch (const NumericalError& e) {
    // Building the System only reads the scenario's constants (no random draw, no policy), so a
    // model CVODE cannot even discretise (e.g. g = 1e130) is bad input: exit status 2.
    throw InputError(OneLine(LocatePlantMessage(scenario, std::string(e.what()) +
                                                              " (the plant's constants cannot be discretised)")));
  }
}

std::string ResolvedScenarioYaml(const rl::ScenarioSpec& spec) {
  YAML::Emitter out;
  out.SetIndent(2);
  out << YAML::Comment("Fully resolved scenario: every plant explicit, every default filled in.");
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << spec.name;
  EmitNumber(out, "sample_period", spec.sample_period);
  out << YAML::Key << "dynamics" << YAML::Value << rl::ToString(spec.dynamics);
  EmitNumber(out, "power_budget", spec.p_max);
  out << YAML::Key << "seed" << YAML::Value << std::to_string(spec.seed);
  out << YAML::Key << "plant_defaults" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::EndMap;
  out << YAML::Key << "plants" << YAML::Value << YAML::BeginSeq;
  for (const rl::PlantSpec& ps : spec.plants) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << ps.name;
    const plants::Plant* p = ps.plant.get();
    WCS_REQUIRE(p != nullptr, "plant '" << ps.name << "' has no model");
    if (const auto* s = dynamic_cast<const plants::ScalarPlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "scalar";
      EmitNumber(out, "alpha", s->alpha());
      EmitNumber(out, "beta", s->beta());
    } else if (const auto* l = dynamic_cast<const plants::LinearPlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "linear";
      out << YAML::Key << "Ac" << YAML::Value;
      EmitMatrix(out, l->Ac());
      out << YAML::Key << "Bc" << YAML::Value;
      EmitMatrix(out, l->Bc());
    } else if (const auto* pe = dynamic_cast<const plants::PendulumPlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "pendulum";
      EmitNumber(out, "g", pe->params().g);
      EmitNumber(out, "length", pe->params().length);
      EmitNumber(out, "mass", pe->params().mass);
      EmitNumber(out, "damping", pe->params().damping);
    } else if (const auto* cp = dynamic_cast<const plants::CartPolePlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "cartpole";
      EmitNumber(out, "g", cp->params().g);
      EmitNumber(out, "cart_mass", cp->params().cart_mass);
      EmitNumber(out, "pole_mass", cp->params().pole_mass);
      EmitNumber(out, "half_length", cp->params().half_length);
    } else if (const auto* ex = dynamic_cast<const plants::ExpressionPlant*>(p)) {
      const plants::ExpressionModel& em = ex->expressions();
      out << YAML::Key << "model" << YAML::Value << "expression";
      // Names and expressions double-quoted, so that every YAML reader takes them as strings
      // (a state named null or on would otherwise read as nothing or as a boolean).
      for (const auto* names : {&em.states, &em.inputs}) {
        out << YAML::Key << (names == &em.states ? "states" : "inputs") << YAML::Value << YAML::Flow << YAML::BeginSeq;
        for (const std::string& v : *names) out << YAML::DoubleQuoted << v;
        out << YAML::EndSeq;
      }
      out << YAML::Key << "params" << YAML::Value << YAML::Flow << YAML::BeginMap;
      for (const auto& [pname, value] : em.params)
        out << YAML::Key << YAML::DoubleQuoted << pname << YAML::Value << FormatNumber(value);
      out << YAML::EndMap;
      out << YAML::Key << "f" << YAML::Value << YAML::BeginSeq;
      for (const std::string& e : em.f) out << YAML::DoubleQuoted << e;
      out << YAML::EndSeq;
      if (em.has_jacobian()) {
        out << YAML::Key << "jacobian" << YAML::Value << YAML::BeginMap;
        for (const auto* J : {&em.dfdx, &em.dfdu}) {
          out << YAML::Key << (J == &em.dfdx ? "dfdx" : "dfdu") << YAML::Value << YAML::BeginSeq;
          for (const auto& row : *J) {
            out << YAML::Flow << YAML::BeginSeq;
            for (const std::string& e : row) out << YAML::DoubleQuoted << e;
            out << YAML::EndSeq;
          }
          out << YAML::EndSeq;
        }
        out << YAML::EndMap;
      }
      out << YAML::Key << "operating_point" << YAML::Value << YAML::Flow << YAML::BeginMap;
      out << YAML::Key << "x" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (Eigen::Index j = 0; j < em.x_op.size(); ++j) out << FormatNumber(em.x_op[j]);
      out << YAML::EndSeq << YAML::Key << "u" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (Eigen::Index j = 0; j < em.u_op.size(); ++j) out << FormatNumber(em.u_op[j]);
      out << YAML::EndSeq << YAML::EndMap;
    } else {
      throw InputError("plant '" + ps.name + "': model '" + p->model() + "' cannot be written to a scenario file");
    }
    out << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
    if (ps.K) {
      out << YAML::Key << "K" << YAML::Value;
      EmitMatrix(out, *ps.K);
    } else {
      out << YAML::Key << "Q" << YAML::Value;
      EmitMatrix(out, ps.controller_Q);
      out << YAML::Key << "R" << YAML::Value;
      EmitMatrix(out, ps.controller_R);
    }
    out << YAML::EndMap;
    out << YAML::Key << "process_noise" << YAML::Value;
    EmitMatrix(out, ps.process_noise);
    out << YAML::Key << "initial_state" << YAML::Value;
    EmitMatrix(out, ps.initial_covariance);
    out << YAML::Key << "cost" << YAML::Value;
    EmitMatrix(out, ps.cost_Q);
    EmitNumber(out, "fading_rate", ps.fading_rate);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "observation" << YAML::Value << YAML::BeginMap;
  EmitNumber(out, "state_variance", spec.observation_state_variance);
  EmitNumber(out, "fading_variance", spec.observation_fading_variance);
  out << YAML::Key << "controller_uses_observation" << YAML::Value
      << (spec.controller_uses_observation ? "true" : "false");
  out << YAML::EndMap;
  out << YAML::Key << "loss_action" << YAML::Value << rl::ToString(spec.loss_action);
  EmitNumber(out, "discount", spec.discount);
  out << YAML::Key << "train" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "episodes"
      << YAML::Value << std::to_string(spec.train_episodes) << YAML::Key << "horizon" << YAML::Value
      << std::to_string(spec.train_horizon) << YAML::EndMap;
  out << YAML::Key << "test" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "episodes"
      << YAML::Value << std::to_string(spec.test_episodes) << YAML::Key << "horizon" << YAML::Value
      << std::to_string(spec.test_horizon) << YAML::EndMap;
  out << YAML::Key << "integrator" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "method" << YAML::Value
      << (spec.integrator.method == plants::IntegratorOptions::Method::kAdams ? "adams" : "bdf");
  EmitNumber(out, "rtol", spec.integrator.rtol);
  EmitNumber(out, "atol", spec.integrator.atol);
  out << YAML::Key << "max_steps" << YAML::Value << std::to_string(spec.integrator.max_steps);
  out << YAML::EndMap;
  out << YAML::EndMap;
  WCS_CHECK(out.good(), "YAML emitter failed: " << out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

}  // namespace wcs::formats

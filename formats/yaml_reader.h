#pragma once
// The typed YAML reader of every wcs file kind (scenario files with their base files and --set
// overrides, the learner section, sweep files). Internal to wcs::formats.
//
// - Provenance: a composed tree holds nodes of several texts (a file, its base files, --set
//   values); YamlSources records which text every node came from, so a message names
//   "FILE:LINE" or "--set KEY=VALUE".
// - One-line errors: YamlReader::Fail throws wcs::InputError "FILE:LINE: KEY.PATH: what was
//   expected, what was found" (newlines escaped, long text cut).
// - Typed reads: maps with their allowed keys, numbers (strict decimal syntax), integers, seeds,
//   booleans, choices, matrices written as a number, a diagonal or a list of rows.
// The reader is passed explicitly to whatever parses (no global state).

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <yaml-cpp/yaml.h>

#include "wcs/common/check.h"

namespace wcs::formats {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

// Text helpers for messages and YAML scalars.

// A number as YAML writes it: shortest round-trip form, ".inf"/".nan", "1.0e-06" not "1e-06".
std::string FormatNumber(double v);
// A computed value for a message (6 significant digits).
std::string Short(double v);
// Makes a string safe for a one-line message: newlines and tabs escaped, long text cut.
std::string OneLine(const std::string& s, std::size_t max_len = std::string::npos);
std::string JoinList(const std::vector<std::string>& items);
std::string Join(const std::string& path, const std::string& key);
std::string Index(const std::string& path, std::size_t i);
std::string Size(Eigen::Index r, Eigen::Index c);
// How a node looks, for "got ..." in messages.
std::string Describe(const YAML::Node& n);
// Strict number syntax: YAML 1.2 core-schema decimal floats and integers (no hex or octal).
bool IsDecimalNumber(const std::string& s);
bool IsNonFiniteLiteral(const std::string& s);
bool IsRuleKey(const std::string& k);
bool IsRuleMap(const YAML::Node& n);
// What is wrong with text yaml-cpp refused: "invalid YAML: MSG", or, for nesting beyond the
// parser's recursion limit (yaml-cpp's DeepRecursion, whose own message is "bad file"), a
// sentence saying so.
std::string YamlProblem(const YAML::ParserException& e);

// A value as a parser sees it: a node (for its text and line), the key path it is reported
// under and, when a generate rule gave a number, that number.
struct Src {
  YAML::Node node;
  std::string path;
  int line = 0;               // 1-based line to report
  bool has_number = false;    // set by linspace / logspace rules
  double number = 0.0;
  bool in_generate = false;   // the value belongs to a generate entry (rules are allowed)
};

// ---------------------------------------------------------------------------------------------
// Provenance. A composed scenario tree holds nodes of several texts (the file, its base files,
// the --set values); yaml-cpp marks say line and column but not which text. As in a compiler's
// source manager, every text gets a range of "global" line numbers (the first text, the file
// named on the command line, starts at 1, so for a lone file global and file lines agree) and
// every node of a text is recorded with the text it came from. The loader passes global lines
// around as before; only the message formatting turns one back into "FILE:LINE" or "--set ...".

class YamlSources {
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
    // A null value has no mark: one given by a --set (plants[0]=null) is kept by identity, so
    // that messages about it name the --set rather than the file.
    if (m.line < 0 && sources_[static_cast<std::size_t>(source)].is_override) markless_.emplace_back(tree, source);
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
    if (m.line < 0) {
      for (const auto& c : markless_)
        if (c.first.is(n)) return sources_[static_cast<std::size_t>(c.second)].first;
      return -1;
    }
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
  std::vector<std::pair<YAML::Node, int>> markless_;  // mark-less nodes of --set values
};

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

class YamlReader {
 public:
  explicit YamlReader(std::string file, const YamlSources* sources = nullptr)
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
      e.key_line = Line(it->first, s.line);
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
    arg.line = it->second.IsNull() ? Line(it->first, s.line) : Line(it->second, s.line);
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
      item.line = item.node.IsNull() ? arg.line : Line(item.node, arg.line);
      return item;
    }
    if (arg.node.size() != 2)
      Fail(arg, "expected two values [first, last], got " + std::to_string(arg.node.size()));
    Src a{arg.node[0], Index(arg.path, 0), Line(arg.node[0], arg.line)};
    Src b{arg.node[1], Index(arg.path, 1), Line(arg.node[1], arg.line)};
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
      Src e{n[r], Index(s.path, r), Line(n[r], s.line)};
      if (n[r].IsSequence() != rows)
        Fail(e, rows ? "expected a row (a list of numbers) like row 0, got " + Describe(n[r])
                     : "expected a number like entry 0 (a flat list is a diagonal), got " + Describe(n[r]));
    }
    if (!rows) {
      w.kind = Written::kDiagonal;
      w.value.resize(static_cast<Eigen::Index>(n.size()), 1);
      for (std::size_t r = 0; r < n.size(); ++r)
        w.value(static_cast<Eigen::Index>(r), 0) = Number(Src{n[r], Index(s.path, r), Line(n[r], s.line)});
      return w;
    }
    const std::size_t cols = n[0].size();
    w.kind = Written::kFull;
    w.value.resize(static_cast<Eigen::Index>(n.size()), static_cast<Eigen::Index>(cols));
    for (std::size_t r = 0; r < n.size(); ++r) {
      const std::string rpath = Index(s.path, r);
      const int rline = Line(n[r], s.line);
      if (n[r].size() == 0) Fail(rline, rpath, "expected a row of numbers, got an empty list");
      if (n[r].size() != cols)
        Fail(rline, rpath, "expected " + std::to_string(cols) + " entries (as many as row 0), got " +
                               std::to_string(n[r].size()));
      for (std::size_t c = 0; c < cols; ++c)
        w.value(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            Number(Src{n[r][c], Index(rpath, c), Line(n[r][c], rline)});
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
  /// "FILE:LINE" (or "--set KEY=VALUE", or "FILE" without a line) of a global line.
  std::string WhereLine(int line) const {
    if (sources_) return sources_->Where(line);
    return line > 0 ? file_ + ":" + std::to_string(line) : file_;
  }
  const YamlSources* sources() const { return sources_; }

  // The (global) 1-based line of a node, else `fallback`.
  int Line(const YAML::Node& n, int fallback) const {
    if (sources_) {
      const int line = sources_->GlobalLine(n);
      return line > 0 ? line : fallback;
    }
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? m.line + 1 : fallback;
  }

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
  const YamlSources* sources_;
};

}  // namespace wcs::formats

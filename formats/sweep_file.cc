// Sweep files: the reader (docs/sweeps.md).

#include "wcs/formats/sweep_file.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <map>
#include <set>
#include <system_error>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "formats/scenario_internal.h"
#include "formats/yaml_reader.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"

namespace wcs::formats {

namespace {

std::string Joined(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// A value for a --set: flow-style YAML of the node.
std::string FlowYaml(const YAML::Node& n) {
  if (n.IsNull()) return "";
  if (n.IsScalar()) return n.Tag() == "!" ? "'" + n.Scalar() + "'" : n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

// For folder names: letters, digits, '.', '+' and '-'; anything else becomes one '_'.
std::string Sanitise(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '[' || c == ']') continue;  // plants[0].alpha -> plants0.alpha
    const bool keep = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-';
    if (keep) out += c;
    else if (!out.empty() && out.back() != '_') out += '_';
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}


// ---------------------------------------------------------------------------------------------
// The sweep file

const std::vector<std::string> kSweepKeys = {"base", "name", "run", "preset", "policies", "grid", "zip", "seeds",
                                             "set", "learner"};

class SweepReader {
 public:
  explicit SweepReader(std::string path) : path_(std::move(path)), R_(path_) {}

  // Errors through the typed reader of every wcs file (formats/yaml_reader.h): one line
  // "FILE:LINE: KEY: ...", newlines escaped, long values cut.
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& key, const std::string& what) const {
    R_.Fail(R_.Line(n, 0), key, what);
  }
  [[noreturn]] void Fail(int line, const std::string& key, const std::string& what) const { R_.Fail(line, key, what); }
  std::string Where(const YAML::Node& n, const std::string& key) const {
    const YAML::Mark m = n.Mark();
    return path_ + (m.line >= 0 ? ":" + std::to_string(m.line + 1) : "") + ": " + key;
  }

  // The entries of a map, keys checked to be scalars and unique (YamlReader::ReadMap).
  std::vector<std::pair<YAML::Node, YAML::Node>> Entries(const YAML::Node& map, const std::string& key) const {
    if (!map.IsMap()) Fail(map, key, "expected a map, got " + Kind(map));
    const YamlReader::MapView m = R_.ReadMap(Src{map, key, R_.Line(map, 0)}, nullptr);
    std::vector<std::pair<YAML::Node, YAML::Node>> out;
    for (const Entry& e : m.entries) out.emplace_back(e.key_node, e.value);
    return out;
  }

  static std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

  static std::string Kind(const YAML::Node& n) {
    switch (n.Type()) {
      case YAML::NodeType::Null: return "nothing";
      case YAML::NodeType::Scalar: return "'" + n.Scalar() + "'";
      case YAML::NodeType::Sequence: return "a list of " + std::to_string(n.size());
      case YAML::NodeType::Map: return "a map";
      default: return "nothing";
    }
  }

  // Nodes of `n` with aliases expanded (each use counted), counting stops past `limit`.
  static std::size_t ExpandedSize(const YAML::Node& n, std::size_t limit, std::size_t count = 0) {
    ++count;
    if (count > limit || !(n.IsMap() || n.IsSequence())) return count;
    for (auto it = n.begin(); it != n.end() && count <= limit; ++it) {
      if (n.IsMap()) {
        count = ExpandedSize(it->first, limit, count);
        count = ExpandedSize(it->second, limit, count);
      } else {
        count = ExpandedSize(*it, limit, count);
      }
    }
    return count;
  }

  // A value of a set:, learner:, grid: or zip: as written is at most kMaxSweepNodes YAML nodes
  // once its aliases are expanded (a few aliases can stand for billions of nodes).
  static constexpr std::size_t kMaxSweepNodes = 100000;
  void RequireSmall(const YAML::Node& n, const std::string& where) const {
    if (ExpandedSize(n, kMaxSweepNodes) > kMaxSweepNodes)
      Fail(n, where, "expected at most " + std::to_string(kMaxSweepNodes) +
                         " YAML nodes once aliases are expanded, got more");
  }

  // The identity of a swept value: a plain decimal number by its value, anything else as written.
  static std::string Canonical(const YAML::Node& n, const std::string& text) {
    if (n.IsScalar() && n.Tag() != "!" && IsDecimalNumber(n.Scalar())) {
      const std::string& t = n.Scalar();
      double x = 0;
      const auto r = std::from_chars(t.data() + (t[0] == '+' ? 1 : 0), t.data() + t.size(), x);
      if (r.ec == std::errc()) return "number " + FormatNumber(x == 0 ? 0.0 : x);
    }
    return "text " + text;
  }

  // A set:/learner: map as overrides, nested maps flattened into key paths.
  void Flatten(const YAML::Node& n, const std::string& key_path, const std::string& where_path,
               std::vector<SweepOverride>* out) const {
    if (n.IsMap() && n.size() > 0) {
      for (const auto& [k, v] : Entries(n, where_path)) Flatten(v, Join(key_path, k.Scalar()), Join(where_path, k.Scalar()), out);
      return;
    }
    const std::string text = key_path + "=" + FlowYaml(n);
    try {
      formats::CheckOverrideSyntax(text);
    } catch (const InputError& e) {
      Fail(n, where_path, std::string("expected a scenario key path and a value: ") + e.what());
    }
    out->push_back({text, Where(n, where_path)});
  }

  // Long (about 200 lines) because it reads the sweep file's keys in the order docs/sweeps.md
  // documents them, each block checking one key with its own message.
  SweepSpec Read(const std::vector<std::string>& extra) const {
    const std::optional<std::string> file_text = formats::TryReadTextFile(path_);
    if (!file_text) throw InputError(path_ + ": cannot open the sweep file");
    YAML::Node root;
    try {
      root = YAML::Load(*file_text);
      if (const int second = SecondDocumentLine(*file_text); second > 0)
        Fail(second, "", "expected one YAML document, got more than one");
    } catch (const YAML::ParserException& e) {
      Fail(e.mark.line >= 0 ? e.mark.line + 1 : 0, "", YamlProblem(e));
    }
    if (!root.IsMap()) Fail(1, "", "expected a map with base, grid and/or zip, seeds and run, got " + Kind(root));
    SweepSpec s;
    s.path = path_;
    std::map<std::string, YAML::Node> top;
    for (const auto& [k, v] : Entries(root, "")) {
      if (std::find(kSweepKeys.begin(), kSweepKeys.end(), k.Scalar()) == kSweepKeys.end())
        Fail(k, k.Scalar(), "unknown key '" + k.Scalar() + "', expected one of " + Joined(kSweepKeys, ", "));
      top[k.Scalar()] = v;
      key_nodes_[k.Scalar()] = k;
    }
    auto has = [&](const std::string& k) { return top.count(k) > 0; };

    if (!has("base")) Fail(1, "base", "missing required key 'base' (the scenario file the sweep varies)");
    const YAML::Node& b = top["base"];
    if (!b.IsScalar() || b.Scalar().empty())
      Fail(key_nodes_["base"], "base", "expected the path of a scenario file, got " + Kind(b));
    std::filesystem::path bp(b.Scalar());
    if (bp.is_relative()) bp = std::filesystem::path(path_).parent_path() / bp;
    s.base = bp.lexically_normal().string();
    if (std::error_code ec; !std::filesystem::exists(s.base, ec)) Fail(b, "base", "cannot open '" + b.Scalar() + "' (" + s.base + ")");

    s.name = std::filesystem::path(path_).stem().string();
    if (has("name")) {
      if (!top["name"].IsScalar() || top["name"].Scalar().empty()) Fail(top["name"], "name", "expected a non-empty name");
      s.name = top["name"].Scalar();
    }
    if (has("run")) {
      const YAML::Node& r = top["run"];
      if (!r.IsScalar() || (r.Scalar() != "baselines" && r.Scalar() != "train"))
        Fail(r.IsNull() ? key_nodes_["run"] : r, "run", "expected baselines or train, got " + Kind(r));
      s.kind = r.Scalar() == "train" ? SweepKind::kTrain : SweepKind::kBaselines;
    }
    if (has("preset")) {
      const YAML::Node& p = top["preset"];
      if (!p.IsScalar() || (p.Scalar() != "tuned" && p.Scalar() != "paper"))
        Fail(p, "preset", "expected tuned or paper, got " + Kind(p));
      s.preset = p.Scalar();
    }
    s.policies = rl::BuiltinPolicyNames();
    if (has("policies")) {
      const YAML::Node& p = top["policies"];
      if (!p.IsSequence() || p.size() == 0)
        Fail(p.IsNull() ? key_nodes_["policies"] : p, "policies", "expected a non-empty list of policies (" +
                                                                      Joined(rl::PolicyRegistry::Global().Names(), ", ") + "), got " + Kind(p));
      s.policies.clear();
      const auto all = rl::PolicyRegistry::Global().Names();
      for (std::size_t i = 0; i < p.size(); ++i) {
        const std::string key = "policies[" + std::to_string(i) + "]";
        if (!p[i].IsScalar() || std::find(all.begin(), all.end(), p[i].Scalar()) == all.end())
          Fail(p[i], key, "expected one of " + Joined(all, ", ") + ", got " + Kind(p[i]));
        if (std::find(s.policies.begin(), s.policies.end(), p[i].Scalar()) != s.policies.end())
          Fail(p[i], key, "expected each policy once, got '" + p[i].Scalar() + "' again");
        s.policies.push_back(p[i].Scalar());
      }
    }
    if (has("seeds")) {
      const YAML::Node& n = top["seeds"];
      auto integer = [&](const YAML::Node& v, const std::string& key, long long lo) -> long long {
        std::size_t used = 0;
        long long x = 0;
        bool ok = v.IsScalar() && !v.Scalar().empty() && v.Tag() != "!";
        if (ok) {
          try {
            x = std::stoll(v.Scalar(), &used);
          } catch (const std::exception&) {
            ok = false;
          }
        }
        if (!ok || used != v.Scalar().size() || x < lo)
          Fail(v, key, "expected an integer >= " + std::to_string(lo) + ", got " + Kind(v));
        return x;
      };
      if (n.IsSequence()) {
        if (n.size() == 0) Fail(n, "seeds", "expected a count or a non-empty list of seeds, got an empty list");
        for (std::size_t i = 0; i < n.size(); ++i) {
          const auto v = static_cast<std::uint64_t>(integer(n[i], "seeds[" + std::to_string(i) + "]", 0));
          if (std::find(s.seeds.begin(), s.seeds.end(), v) != s.seeds.end())
            Fail(n[i], "seeds[" + std::to_string(i) + "]", "expected distinct seeds, got " + n[i].Scalar() + " again");
          s.seeds.push_back(v);
        }
        s.seed_count = static_cast<int>(s.seeds.size());
      } else {
        const long long c = integer(n.IsNull() ? key_nodes_["seeds"] : n, "seeds", 1);
        if (c > 100000) Fail(n, "seeds", "expected a count of at most 100000, got " + n.Scalar());
        s.seed_count = static_cast<int>(c);
      }
    }

    // Swept keys: grid (each an axis) and zip (one axis, lists of one length).
    std::vector<std::vector<SweepValue>> axis_values;  // per axis, per value index: the values of all its keys
    std::vector<std::size_t> axis_size;
    std::set<std::string> swept;
    auto read_lists = [&](const std::string& section, std::vector<std::pair<std::string, std::vector<SweepValue>>>* out) {
      const YAML::Node& g = top[section];
      if (g.IsNull()) Fail(key_nodes_[section], section, "expected a map of key path -> list of values, got nothing");
      for (const auto& [k, v] : Entries(g, section)) {
        const std::string key = k.Scalar();
        const std::string where = section + "." + key;
        try {
          formats::CheckOverrideSyntax(key + "=0");
        } catch (const InputError& e) {
          const std::string m = e.what();  // "--set KEY=0: why"
          Fail(k, where, "expected a scenario key path such as power_budget or plants[2].alpha: " +
                             m.substr(std::min(m.size(), m.find(": ") + 2)));
        }
        if (swept.count(key)) Fail(k, where, "expected each key to be swept once, got '" + key + "' again");
        swept.insert(key);
        if (!v.IsSequence() || v.size() == 0)
          Fail(v.IsNull() ? k : v, where, "expected a non-empty list of values, got " + Kind(v));
        std::vector<SweepValue> values;
        std::vector<std::string> same;  // what makes two values equal: numbers by value (1, 1.0, 1e0)
        for (std::size_t i = 0; i < v.size(); ++i) {
          const std::string at = where + "[" + std::to_string(i) + "]";
          RequireSmall(v[i], at);
          const std::string text = FlowYaml(v[i]);
          same.push_back(Canonical(v[i], text));
          for (std::size_t j = 0; j < i; ++j)
            if (same[j] == same[i])
              Fail(v[i], at, "expected distinct values, got " + OneLine(text, 60) +
                                 (values[j].value == text ? " again" : " again (equal to " + OneLine(values[j].value, 40) + ", " + where + "[" + std::to_string(j) + "])"));
          values.push_back({key, text, Where(v[i], where + "[" + std::to_string(i) + "]")});
        }
        out->emplace_back(key, std::move(values));
      }
    };
    std::vector<std::pair<std::string, std::vector<SweepValue>>> grid, zip;
    if (has("grid")) read_lists("grid", &grid);
    if (has("zip")) read_lists("zip", &zip);
    for (const auto& [key, values] : grid) {
      s.keys.push_back(key);
      s.axes.push_back({key});
    }
    if (!zip.empty()) {
      std::vector<std::string> zkeys;
      for (const auto& [key, values] : zip) {
        if (values.size() != zip.front().second.size()) {
          const YAML::Node& z = top["zip"];
          Fail(z[key], "zip." + key,
               "expected " + std::to_string(zip.front().second.size()) + " values (as many as zip." + zip.front().first +
                   "), got " + std::to_string(values.size()));
        }
        s.keys.push_back(key);
        zkeys.push_back(key);
      }
      s.axes.push_back(zkeys);
    }

    // Fixed overrides: set:, then learner: (as learner.KEY), then the command line.
    if (has("set")) {
      if (top["set"].IsNull()) Fail(key_nodes_["set"], "set", "expected a map of key path -> value, got nothing");
      if (!top["set"].IsMap()) Fail(top["set"], "set", "expected a map of key path -> value, got " + Kind(top["set"]));
      RequireSmall(top["set"], "set");
      Flatten(top["set"], "", "set", &s.fixed);
    }
    if (has("learner")) {
      if (!top["learner"].IsMap() || top["learner"].size() == 0)
        Fail(top["learner"].IsNull() ? key_nodes_["learner"] : top["learner"], "learner",
             "expected a map of learner options (as in a scenario's learner: section)");
      RequireSmall(top["learner"], "learner");
      Flatten(top["learner"], "learner", "learner", &s.fixed);
    }
    for (const std::string& e : extra) {
      formats::CheckOverrideSyntax(e);
      s.fixed.push_back({e, ""});
    }

    // Points: the cartesian product of the axes, the last axis varying fastest.
    std::vector<std::size_t> sizes;
    for (const auto& [key, values] : grid) sizes.push_back(values.size());
    if (!zip.empty()) sizes.push_back(zip.front().second.size());
    std::size_t total = 1;
    for (std::size_t n : sizes) {
      total *= n;
      if (total > 1000000) Fail(1, "grid", "expected at most 1e6 points, got more");
    }
    const int width = std::max<int>(3, static_cast<int>(std::to_string(total > 0 ? total - 1 : 0).size()));
    std::vector<std::size_t> idx(sizes.size(), 0);
    for (std::size_t p = 0; p < total; ++p) {
      SweepPoint pt;
      pt.index = static_cast<int>(p);
      for (std::size_t a = 0; a < grid.size(); ++a) pt.values.push_back(grid[a].second[idx[a]]);
      if (!zip.empty())
        for (const auto& [key, values] : zip) pt.values.push_back(values[idx.back()]);
      std::string digits = std::to_string(p);
      std::string name = "p" + std::string(static_cast<std::size_t>(width) - std::min(digits.size(), static_cast<std::size_t>(width)), '0') + digits;
      for (const SweepValue& v : pt.values) name += "_" + Sanitise(v.key) + "-" + Sanitise(v.value);
      if (name.size() > 120) name.resize(120);
      pt.name = name;
      s.points.push_back(pt);
      for (std::size_t a = sizes.size(); a-- > 0;) {
        if (++idx[a] < sizes[a]) break;
        idx[a] = 0;
      }
    }
    return s;
  }

 private:
  std::string path_;
  YamlReader R_;
  mutable std::map<std::string, YAML::Node> key_nodes_;
};


}  // namespace

SweepSpec LoadSweep(const std::string& path, const std::vector<std::string>& extra) {
  return SweepReader(path).Read(extra);
}

}  // namespace wcs::formats

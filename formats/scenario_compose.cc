// Scenario files: composition of base files (`base:`) and --set overrides into one YAML tree
// before it is parsed (docs/scenario-format.md, "Composing scenarios").

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "formats/scenario_internal.h"
#include "formats/yaml_reader.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"

namespace wcs::formats {

namespace {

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
  // The --set is echoed cut to 120 characters, so that what is wrong stays in the line.
  throw InputError(OneLine("--set " + OneLine(text, 120) + ": " + (path.empty() ? "" : path + ": ") + what, 600));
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
  explicit Composer(YamlSources& sources) : S_(sources) {}

  // The tree of `path` (whose text is `text`) with its base files merged under it. `chain` holds
  // the files being loaded (canonical, outermost first) to find cycles; `names` the same as named.
  YAML::Node File(const std::string& path, const std::string& text, std::vector<std::string>& chain,
                  std::vector<std::string>& names) {
    const int src = S_.Add(path, false, text);
    const YamlReader L(path, &S_);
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
      L.Fail(S_.GlobalLine(src, e.mark.line >= 0 ? e.mark.line + 1 : 0), "", YamlProblem(e));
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
    std::optional<std::string> base_text;
    try {
      base_text = TryReadTextFile(base_path);
    } catch (const InputError& e) {  // a directory, a FIFO, a device, too large
      L.Fail(line, "base", "'" + written + "': " + e.what());
    }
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
      YamlReader(base_path, &S_).Fail(Line(base, S_.GlobalLine(src + 1, 1)), "",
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
    const int src = S_.Add("--set " + OneLine(text, 120), true, value_text);
    YAML::Node value;
    try {
      value = YAML::Load(value_text);
    } catch (const YAML::ParserException& e) {
      FailOverride(text, key, dynamic_cast<const YAML::DeepRecursion*>(&e) ? YamlProblem(e) : "invalid YAML value: " + e.msg);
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

  YamlSources& S_;
};


}  // namespace

int SecondDocumentLine(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentCounter counter;
  for (int n = 0; n < 2 && parser.HandleNextDocument(counter); ++n) {
  }
  return counter.documents > 1 ? counter.second_line : 0;
}

void CheckOverrideSyntax(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    FailOverride(text, "", "expected KEY.PATH=VALUE, e.g. power_budget=8 or plants[2].alpha=1.5, got " +
                               std::string(eq == 0 ? "no key before '='" : "no '='"));
  ParseKeyPath(text, text.substr(0, eq));
  const std::string value = text.substr(eq + 1);
  try {
    YAML::Load(value);
    // A value is one YAML document: "8\n---\n9" would silently keep the first.
    if (const int second = SecondDocumentLine(value); second > 0)
      FailOverride(text, text.substr(0, eq), "expected one YAML value, got several YAML documents (a second starts at line " +
                                                 std::to_string(second) + " of the value)");
  } catch (const YAML::ParserException& e) {
    FailOverride(text, text.substr(0, eq), dynamic_cast<const YAML::DeepRecursion*>(&e) ? YamlProblem(e) : "invalid YAML value: " + e.msg);
  }
}

YAML::Node ComposeScenario(YamlSources& sources, const std::string& path, const std::string& text,
                           const std::vector<std::string>& overrides) {
  Composer composer(sources);
  std::vector<std::string> chain = {Canonical(path)}, names = {path};
  YAML::Node root = composer.File(path, text, chain, names);
  if (root.IsMap())  // otherwise the parser reports the file itself
    for (const std::string& o : overrides) root = composer.Override(root, o);
  return root;
}

}  // namespace wcs::formats

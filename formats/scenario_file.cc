// Scenario files (YAML) <-> rl::ScenarioSpec: loading (composition in scenario_compose.cc, the
// typed parse in scenario_parse.cc, writing in scenario_write.cc) and building the System with
// errors located in the file.

#include "wcs/formats/scenario_file.h"

#include <cerrno>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/scenario_internal.h"
#include "formats/yaml_reader.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"

namespace wcs::formats {

LoadedScenario ParseScenario(const std::string& text, const std::string& path,
                             const std::vector<std::string>& overrides) {
  auto sources = std::make_shared<YamlSources>();
  const YAML::Node root = ComposeScenario(*sources, path, text, overrides);
  LoadedScenario out = ParseScenarioTree(root, YamlReader(path, sources.get()));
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

std::string LocateError(const std::map<std::string, SourceLocation>& locations, const std::string& file,
                        const InputError& error) {
  const std::string& key = error.key_path();
  const SourceLocation* best = nullptr;
  std::size_t best_len = 0;
  for (const auto& [path, loc] : locations) {
    const bool prefix = key.compare(0, path.size(), path) == 0 &&
                        (key.size() == path.size() || key[path.size()] == '.' || key[path.size()] == '[');
    if (prefix && (best == nullptr || path.size() > best_len)) {
      best = &loc;
      best_len = path.size();
    }
  }
  if (best == nullptr) return OneLine(file + ": " + (key.empty() ? "" : key + ": ") + error.detail(), 400);
  const std::string written = best->path + key.substr(best_len);
  return OneLine(best->where + ": " + (written.empty() ? "" : written + ": ") + error.detail(), 400);
}

std::string LocateError(const LoadedScenario& scenario, const InputError& error) {
  return LocateError(scenario.locations, scenario.path, error);
}

rl::System BuildSystem(const LoadedScenario& scenario) {
  try {
    return rl::System(scenario.spec);
  } catch (const InputError& e) {
    throw InputError(LocateError(scenario, e));
  }
}

}  // namespace wcs::formats

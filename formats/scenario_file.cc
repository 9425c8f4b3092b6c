// Scenario files (YAML) <-> rl::ScenarioSpec: loading (composition in scenario_compose.cc, the
// typed parse in scenario_parse.cc, writing in scenario_write.cc) and building the System with
// errors located in the file.

#include "wcs/formats/scenario_file.h"

#include <cerrno>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "formats/scenario_internal.h"
#include "formats/yaml_reader.h"
#include "wcs/common/check.h"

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
  std::string text;
  if (!ReadText(path, &text)) throw InputError(OneLine(path + ": cannot open: " + std::strerror(errno)));
  return ParseScenario(text, path, overrides);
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

}  // namespace wcs::formats

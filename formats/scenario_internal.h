#pragma once
// The parts of the scenario-file reader (internal to wcs::formats): composition of base files
// and --set overrides into one tree (scenario_compose.cc), and the typed parse of that tree into
// an rl::ScenarioSpec (scenario_parse.cc).

#include <map>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "formats/yaml_reader.h"
#include "wcs/formats/scenario_file.h"

namespace wcs::formats {

/// The tree of the file `path` (text `text`) with its base files merged under it and then the
/// overrides applied, every node registered in `sources`. Throws wcs::InputError.
YAML::Node ComposeScenario(YamlSources& sources, const std::string& path, const std::string& text,
                           const std::vector<std::string>& overrides);

/// The 1-based line where the second YAML document of `text` starts, or 0 for one document (or
/// none). Counts with yaml-cpp's event parser; throws YAML::ParserException.
int SecondDocumentLine(const std::string& text);

/// Parses a composed scenario tree (`reader` knows its sources). Throws wcs::InputError.
LoadedScenario ParseScenarioTree(const YAML::Node& root, const YamlReader& reader);

/// LocateError over a locations map; `file` names the scenario when nothing was recorded.
std::string LocateError(const std::map<std::string, SourceLocation>& locations, const std::string& file,
                        const InputError& error);

}  // namespace wcs::formats

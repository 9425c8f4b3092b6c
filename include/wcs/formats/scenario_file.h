#pragma once
// Scenario files (YAML) <-> rl::ScenarioSpec. The only place that knows the file format; see
// docs/scenario-format.md.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "wcs/common/check.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/scenario.h"

namespace wcs::formats {

/// A scenario as loaded from a file: the typed spec plus where things came from, so that errors
/// found later (e.g. an unstabilisable plant while building the System) can name the line.
class YamlSources;

/// Where a value of a spec was written: "FILE:LINE" (or "--set KEY=VALUE") and its key path as
/// written there ("plant_defaults.cost", "plants[0].generate.alpha.linspace").
struct SourceLocation {
  std::string where;
  std::string path;
};

struct LoadedScenario {
  rl::ScenarioSpec spec;
  std::string path;                       ///< file it came from, as given
  std::map<std::string, int> plant_line;  ///< plant name -> 1-based line of its entry (in plant_where's file)
  /// plant name -> where its entry was written: "FILE:LINE" (a base file's when it came from
  /// there) or "--set KEY=VALUE".
  std::map<std::string, std::string> plant_where;
  std::vector<std::string> overrides;     ///< the --set overrides applied, in order ("KEY.PATH=VALUE")
  /// Spec key path ("power_budget", "plants[3]", "plants[3].cost") -> where its value was
  /// written: the map LocateError uses to put a file and line on a structured InputError.
  std::map<std::string, SourceLocation> locations;
  /// The composed YAML tree (base files merged, overrides applied) the spec was read from; other
  /// sections (learner:) are read from it with LocateNode for their messages.
  YAML::Node tree;
  std::shared_ptr<const YamlSources> sources;  ///< where each node of `tree` was written
};

/// Reads and validates a scenario file. Throws wcs::InputError with a one-line message of the
/// form "FILE:LINE: KEY.PATH: what was expected, what was found" for syntax errors, unknown keys,
/// wrong types, missing values, bad matrix shapes and values out of range.
///
/// Composition (docs/scenario-format.md, "Composing scenarios"): a top-level `base: FILE` (relative
/// to the including file) is loaded first and the file's keys are merged over it (maps deeply, the
/// including file's value winning; lists and scalars replaced whole); bases chain, a cycle is an
/// error. Then each override "KEY.PATH=VALUE" (e.g. "plants[2].alpha=1.5",
/// "observation.state_variance=0.1"; VALUE is YAML) replaces or adds one value of the merged tree,
/// in order, before anything is validated. A message about a value names where it was written: the
/// base file and its line, or "--set KEY.PATH=VALUE" for an override.
LoadedScenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides);
LoadedScenario LoadScenario(const std::string& path);

/// Same, from text; `path` is used in messages and to resolve a `base:` file.
LoadedScenario ParseScenario(const std::string& text, const std::string& path,
                             const std::vector<std::string>& overrides = {});

/// "FILE:LINE" (or "--set KEY=VALUE") where `node` of `scenario.tree` was written; the scenario's
/// path when the node's origin is unknown.
std::string LocateNode(const LoadedScenario& scenario, const YAML::Node& node);

/// Checks the syntax of one override "KEY.PATH=VALUE" (without applying it); throws
/// wcs::InputError "--set TEXT: ..." when it is malformed.
void CheckOverrideSyntax(const std::string& text);

/// The one-line message of a structured `error` about scenario.spec (thrown by its Validate() or
/// by rl::System, key path in spec terms): "FILE:LINE: WRITTEN.PATH: DETAIL" for the longest
/// recorded prefix of the key path, "FILE: KEY.PATH: DETAIL" when nothing was recorded.
std::string LocateError(const LoadedScenario& scenario, const InputError& error);

/// Builds the System (linearisation, discretisation, LQR), rethrowing its wcs::InputError with
/// the file and the plant's line in front (LocateError).
rl::System BuildSystem(const LoadedScenario& scenario);

/// The fully resolved scenario as YAML (every plant listed explicitly, every default filled in).
/// ParseScenario of this text gives back an equal spec.
std::string ResolvedScenarioYaml(const rl::ScenarioSpec& spec);

}  // namespace wcs::formats

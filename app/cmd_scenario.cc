// wcs scenario check: load a scenario (base files merged, --set overrides applied), validate it
// completely (including linearisation, discretisation and the LQR gains of rl::System) and print
// the fully resolved scenario.

#include <iostream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/presets.h"

namespace wcs::app {

namespace {

bool HasLearnerSection(const formats::LoadedScenario& sc) {
  if (!sc.tree.IsMap()) return false;
  for (auto it = sc.tree.begin(); it != sc.tree.end(); ++it)
    if (it->first.IsScalar() && it->first.Scalar() == "learner") return true;
  return false;
}

int RunScenarioCheck(const Args& args) {
  po::options_description options("options");
  std::string scenario_path;
  std::vector<std::string> overrides;
  options.add_options()("scenario", po::value(&scenario_path)->required(), "scenario file (YAML)");
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("scenario check", "SCENARIO [--set KEY.PATH=VALUE ...]", args, options, positional, vm))
    return 0;
  const formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  formats::BuildSystem(scenario);
  std::string text = formats::ResolvedScenarioYaml(scenario.spec);
  if (HasLearnerSection(scenario)) text += formats::LearnerYaml(formats::ParseLearner(scenario, rl::TunedLearner()));
  std::cout << text;
  return 0;
}

}  // namespace

int RunScenario(const Args& args) {
  const std::string usage =
      "usage: wcs scenario check SCENARIO [--set KEY.PATH=VALUE ...]\n\n"
      "  check   validate a scenario completely (base files, overrides, plants, linearisation,\n"
      "          discretisation, LQR) and print it fully resolved\n";
  if (args.empty()) {
    std::cerr << usage;
    return 2;
  }
  if (args[0] == "--help" || args[0] == "-h") {
    std::cout << usage;
    return 0;
  }
  if (args[0] == "check") return RunScenarioCheck(Args(args.begin() + 1, args.end()));
  throw InputError("scenario: unknown subcommand '" + args[0] + "', expected check (see: wcs scenario --help)");
}

}  // namespace wcs::app

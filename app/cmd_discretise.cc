// wcs discretise: the sampled-data model of every plant, x+ - x* = A (x - x*) + B (u - u*), with
// the linearisation (Ac, Bc) it came from and the controller gain K.

#include <iostream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"

namespace wcs::app {

int RunDiscretise(const Args& args) {
  po::options_description options("options");
  std::string scenario_path;
  std::vector<std::string> overrides;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML)")
      ("json", "print JSON: {\"sample_period\", \"plants\": [{\"name\", \"model\", \"x_star\", \"u_star\", \"Ac\", \"Bc\", \"A\", \"B\", \"K\"}]}");
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("discretise", "SCENARIO [--json] [--set KEY.PATH=VALUE ...]", args, options, positional, vm))
    return 0;

  const formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  const rl::System system = formats::BuildSystem(scenario);
  std::cout << (vm.count("json") ? formats::DiscretisationJson(system) : formats::DiscretisationText(system));
  return 0;
}

}  // namespace wcs::app

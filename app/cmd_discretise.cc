// wcs discretise: the sampled-data model of every plant, x+ - x* = A (x - x*) + B (u - u*), with
// the linearisation (Ac, Bc) it came from and the controller gain K.

#include <iomanip>
#include <iostream>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "wcs/formats/output.h"
#include "wcs/formats/scenario_file.h"

namespace wcs::app {

namespace {

void PrintMatrix(std::ostream& os, const char* label, const Eigen::MatrixXd& M) {
  const Eigen::IOFormat fmt(10, 0, ", ", "\n", "      [", "]");
  os << "    " << label << " (" << M.rows() << "x" << M.cols() << "):\n" << M.format(fmt) << "\n";
}

}  // namespace

int RunDiscretise(const Args& args) {
  po::options_description options("options");
  std::string scenario_path;
  std::vector<std::string> overrides;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML)")
      ("json", "print JSON: {\"sample_period\", \"plants\": [{\"name\", \"Ac\", \"Bc\", \"A\", \"B\", \"K\"}]}");
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("discretise", "SCENARIO [--json] [--set KEY.PATH=VALUE ...]", args, options, positional, vm))
    return 0;

  const formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  const rl::System system = formats::BuildSystem(scenario);
  std::ostringstream os;
  if (vm.count("json")) {
    os << "{\"sample_period\": " << formats::FormatDouble(system.spec().sample_period) << ", \"plants\": [";
    bool first = true;
    for (const rl::PlantModel& pm : system.plants()) {
      os << (first ? "" : ", ") << "{\"name\": " << formats::JsonString(pm.name)
         << ", \"model\": " << formats::JsonString(pm.plant->model())
         << ", \"Ac\": " << formats::MatrixJson(pm.linearisation.Ac) << ", \"Bc\": " << formats::MatrixJson(pm.linearisation.Bc)
         << ", \"A\": " << formats::MatrixJson(pm.discretisation.A) << ", \"B\": " << formats::MatrixJson(pm.discretisation.B)
         << ", \"K\": " << formats::MatrixJson(pm.K) << "}";
      first = false;
    }
    os << "]}\n";
  } else {
    os << "scenario " << system.spec().name << ": " << system.m() << " plants, Ts = "
       << system.spec().sample_period << " s\n"
       << "x+ - x* = A (x - x*) + B (u - u*),  u = u* - K (x - x*)\n";
    for (const rl::PlantModel& pm : system.plants()) {
      os << "\n  " << pm.name << " (" << pm.plant->model() << ", n = " << pm.n << ", q = " << pm.q
         << (pm.plant->is_linear() ? "" : pm.linearisation.analytic ? ", analytic linearisation"
                                                                     : ", numerical linearisation")
         << ")\n";
      PrintMatrix(os, "Ac", pm.linearisation.Ac);
      PrintMatrix(os, "Bc", pm.linearisation.Bc);
      PrintMatrix(os, "A", pm.discretisation.A);
      PrintMatrix(os, "B", pm.discretisation.B);
      PrintMatrix(os, "K", pm.K);
    }
  }
  std::cout << os.str();
  return 0;
}

}  // namespace wcs::app

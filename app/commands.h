#pragma once
// The wcs subcommands. Each takes the arguments after its name and returns the exit status;
// bad input is thrown as wcs::InputError (main prints one line and exits 2).

#include <string>
#include <vector>

namespace wcs::app {

using Args = std::vector<std::string>;

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const Args& args);
};

int RunDiscretise(const Args& args);
int RunSimulate(const Args& args);
int RunTrain(const Args& args);
int RunEvaluate(const Args& args);
int RunReproduce(const Args& args);
int RunBench(const Args& args);
int RunScenario(const Args& args);
int RunSweep(const Args& args);
int RunLinearisationStudy(const Args& args);
int RunDp(const Args& args);

/// Every command, in the order `wcs --help` lists them.
const std::vector<Command>& Commands();

}  // namespace wcs::app

#include "app/commands.h"

namespace wcs::app {

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"discretise", "linearise and discretise every plant, print Ac, Bc, A, B and the LQR gain K", &RunDiscretise},
      {"simulate", "run a scenario under baseline allocations and report test costs", &RunSimulate},
      {"train", "learn an allocation policy with REINFORCE (model-free)", &RunTrain},
      {"evaluate", "compare a learned policy with the baselines on common random numbers", &RunEvaluate},
      {"reproduce", "pre-train, train, evaluate and plot one of the paper's experiments", &RunReproduce},
      {"bench", "time the simulator, the network, training and evaluation (docs/performance.md)", &RunBench},
      {"scenario", "scenario check: validate a scenario (base files, --set) and print it resolved", &RunScenario},
      {"sweep", "run a scenario over a grid of parameters and seeds (resumable, shards, MPI)", &RunSweep},
      {"linearisation-study", "nonlinear vs linearised closed loops over initial-state amplitudes, and the learning cross-check", &RunLinearisationStudy},
      {"dp", "the exact dynamic-programming optimum and policy for 1 or 2 scalar plants, with its error bound", &RunDp},
  };
  return commands;
}

}  // namespace wcs::app

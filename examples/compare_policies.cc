// compare_policies: two allocation policies of one's own (my_policies.h) next to the built-in
// baselines, on common random numbers, with nothing but the installed wcs library.
//
//   compare_policies SCENARIO [--episodes N] [--seed S] [--threads K] [--json]
//
// Every policy runs the same episodes with the same random draws (initial states, fading,
// observation noise, packets, process noise), so differences come from the policies alone. The
// first policy, all-to-best, is the one the others are compared with: the "wins" column is the
// fraction of episodes in which all-to-best costs strictly less (ties count one half); the ratio
// is each policy's mean cost over control-aware's. Without --json a table, with --json the same
// statistics as one JSON object (wcs::formats::EvaluationJson) and nothing else on stdout.
// Bad input: one line on stderr, exit status 2.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "my_policies.h"
#include "wcs/common/check.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"

namespace {

const char kUsage[] = "usage: compare_policies SCENARIO [--episodes N] [--seed S] [--threads K] [--json]\n";

// A whole non-negative integer of at most `max`, or an InputError naming the flag.
long long ParseCount(const std::string& flag, const std::string& text, long long min, long long max) {
  std::size_t used = 0;
  long long v = -1;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || v < min || v > max)
    throw wcs::InputError(flag + ": expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) +
                          "], got '" + text + "'");
  return v;
}

int Run(int argc, char** argv) {
  std::string scenario_path;
  long long episodes = -1, seed = -1, threads = 1;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw wcs::InputError(a + ": expected a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--episodes") {
      episodes = ParseCount(a, value(), 1, 100000000);
    } else if (a == "--seed") {
      seed = ParseCount(a, value(), 0, (1LL << 62));
    } else if (a == "--threads") {
      threads = ParseCount(a, value(), 1, 1024);
    } else if (a == "--json") {
      json = true;
    } else if (!a.empty() && a[0] == '-') {
      throw wcs::InputError("unknown option '" + a + "' (" + std::string(kUsage, sizeof kUsage - 2) + ")");
    } else if (scenario_path.empty()) {
      scenario_path = a;
    } else {
      throw wcs::InputError("expected one scenario file, got a second: '" + a + "'");
    }
  }
  if (scenario_path.empty()) throw wcs::InputError("expected a scenario file (" + std::string(kUsage, sizeof kUsage - 2) + ")");

  my_policies::RegisterMyPolicies();

  wcs::formats::LoadedScenario scenario = wcs::formats::LoadScenario(scenario_path);
  if (seed >= 0) scenario.spec.seed = static_cast<std::uint64_t>(seed);
  const wcs::rl::System system = wcs::formats::BuildSystem(scenario);

  wcs::rl::SimulationOptions options;
  options.episodes = episodes > 0 ? static_cast<int>(episodes) : system.spec().test_episodes;
  options.horizon = system.spec().test_horizon;
  options.seed = system.spec().seed;
  options.threads = static_cast<int>(threads);

  // Ours first (all-to-best is the one compared with every other), then the built-ins.
  std::vector<std::string> names = {"all-to-best", "one-at-a-time"};
  for (const std::string& b : wcs::rl::BuiltinPolicyNames()) names.push_back(b);
  const wcs::rl::Evaluation ev = wcs::rl::EvaluateNamedPolicies(system, nullptr, names, options);

  if (json) {
    std::cout << wcs::formats::EvaluationJson(ev, "control-aware") << "\n";
  } else {
    std::printf("scenario %s: %d plants, p_max %g, %d episodes x %d steps, seed %llu, common random numbers\n",
                system.spec().name.c_str(), system.m(), system.layout().p_max, options.episodes, options.horizon,
                static_cast<unsigned long long>(options.seed));
    std::printf("/control-aware: mean cost over control-aware's; wins: episodes where %s costs less (ties: 1/2)\n",
                names.front().c_str());
    std::cout << wcs::formats::EvaluationTable(ev, "control-aware");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const wcs::InputError& e) {
    std::cerr << "compare_policies: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "compare_policies: failure: " << e.what() << "\n";
    return 1;
  }
}

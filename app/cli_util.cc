#include "app/cli_util.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/rl/policy_registry.h"

namespace wcs::app {

bool ParseCommandLine(const std::string& command, const std::string& usage, const Args& args,
                      const po::options_description& options,
                      const po::positional_options_description& positional, po::variables_map& vm) {
  po::options_description all;
  all.add(options);
  all.add_options()("help,h", "show this help");
  try {
    po::store(po::command_line_parser(args).options(all).positional(positional).run(), vm);
    if (vm.count("help")) {
      std::cout << "usage: wcs " << command << " " << usage << "\n\n" << all << "\n";
      return false;
    }
    po::notify(vm);
  } catch (const po::error& e) {
    throw InputError(std::string(e.what()) + " (see: wcs " + command + " --help)");
  }
  return true;
}

void AddSetOption(po::options_description& options, std::vector<std::string>* overrides) {
  options.add_options()("set", po::value(overrides)->composing(),
                        "override a scenario value, e.g. --set power_budget=8 --set plants[2].alpha=1.5 "
                        "(KEY.PATH=VALUE, VALUE is YAML; repeatable, applied in order)");
}

std::vector<int> ParseSizes(const std::string& flag, const std::string& text) {
  std::vector<int> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, end - pos);
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    WCS_REQUIRE(!item.empty() && used == item.size() && v >= 1 && v <= 4096,
                flag << ": expected comma-separated layer sizes in [1, 4096], e.g. 64,64, got '" << text << "'");
    out.push_back(v);
    pos = end + 1;
  }
  return out;
}


std::string PolicyNamesHelp() {
  std::string s;
  for (const std::string& name : rl::PolicyRegistry::Global().Names()) s += (s.empty() ? "" : ", ") + name;
  for (const std::string& name : rl::PolicyRegistry::Global().ArgumentNames()) s += (s.empty() ? "" : ", ") + name;
  return s;
}

}  // namespace wcs::app

namespace wcs::app {

void AddStatisticsOptions(po::options_description& options, StatisticsFlags* flags) {
  options.add_options()
      ("reference", po::value(&flags->reference),
       "policy the others are paired with (ratio and difference of means, win rate) [default: control-aware if evaluated, else the first]")
      ("interval", po::value(&flags->interval)->default_value(flags->interval),
       "bootstrap interval: percentile or bca")
      ("resamples", po::value(&flags->resamples)->default_value(flags->resamples), "bootstrap resamples of the episodes")
      ("level", po::value(&flags->level)->default_value(flags->level, formats::FormatDouble(flags->level)),
       "confidence level of every interval")
      ("per-plant", "print the per-plant breakdown (mean cost, delivered packets, power, diverged) too");
}

rl::StatisticsOptions StatisticsFromFlags(const StatisticsFlags& flags) {
  WCS_REQUIRE(flags.interval == "percentile" || flags.interval == "bca",
              "--interval: expected percentile or bca, got '" << flags.interval << "'");
  WCS_REQUIRE(flags.resamples >= 100 && flags.resamples <= 1000000,
              "--resamples: expected an integer in [100, 1e6], got " << flags.resamples);
  WCS_REQUIRE(flags.level >= 0.5 && flags.level < 1.0, "--level: expected a number in [0.5, 1), got " << flags.level);
  rl::StatisticsOptions o;
  o.method = flags.interval == "bca" ? rl::IntervalMethod::kBCa : rl::IntervalMethod::kPercentile;
  o.resamples = flags.resamples;
  o.level = flags.level;
  return o;
}

}  // namespace wcs::app

namespace wcs::app {

std::string CommandLine(const std::string& command, const Args& args) {
  std::string out = "wcs " + command;
  for (const std::string& a : args) {
    const bool plain = !a.empty() && a.find_first_of(" \t'\"$\\") == std::string::npos;
    if (plain) {
      out += " " + a;
      continue;
    }
    out += " '";
    for (char c : a) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    out += "'";
  }
  return out;
}

}  // namespace wcs::app

#pragma once
// Helpers shared by the subcommands: option parsing with one-line errors, JSON scalars.

#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "app/commands.h"
#include "wcs/rl/statistics.h"

namespace wcs::app {

namespace po = boost::program_options;

/// Parses `args` against `options` (+ positional names); returns false after printing help when
/// --help was given. Unknown or malformed options throw wcs::InputError with the flag named.
bool ParseCommandLine(const std::string& command, const std::string& usage, const Args& args,
                      const po::options_description& options,
                      const po::positional_options_description& positional, po::variables_map& vm);

/// Adds `--set KEY.PATH=VALUE` (repeatable; scenario overrides, see docs/scenario-format.md)
/// to `options`, collecting the values in order into `*overrides` (which must outlive the parse).
void AddSetOption(po::options_description& options, std::vector<std::string>* overrides);

/// "64,64" -> {64, 64}; throws wcs::InputError naming `flag` unless every entry is an integer in
/// [1, 4096].
std::vector<int> ParseSizes(const std::string& flag, const std::string& text);


/// The flags of the statistics of simulate and evaluate (docs/statistics.md): --reference NAME,
/// --interval percentile|bca, --resamples B, --level L, --per-plant. Values land in `*flags`,
/// which must outlive the parse; StatisticsFromFlags checks and converts them.
struct StatisticsFlags {
  std::string reference;
  std::string interval = "percentile";
  int resamples = 2000;
  double level = 0.95;
};
void AddStatisticsOptions(po::options_description& options, StatisticsFlags* flags);
/// Throws wcs::InputError naming the flag for a value out of range.
rl::StatisticsOptions StatisticsFromFlags(const StatisticsFlags& flags);

/// "wcs COMMAND ARG ...", arguments with spaces or quotes single-quoted, for reports.
std::string CommandLine(const std::string& command, const Args& args);

/// The registered policies, "equal, control-aware, myopic-optimal, ...", for help texts.
std::string PolicyNamesHelp();

}  // namespace wcs::app

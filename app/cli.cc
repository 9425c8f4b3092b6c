// wcs::app::Main: dispatches to one subcommand; bad input exits with status 2 and one line on
// stderr, numerical failure with status 1.

#include <algorithm>
#include <exception>
#include <iostream>
#include <string>

#include "app/commands.h"
#include "wcs/app/cli.h"
#include "wcs/common/allocator.h"
#include "wcs/common/check.h"
#include "wcs/common/simd.h"
#include "wcs/formats/dp_table.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/version.h"

namespace {

void PrintHelp() {
  std::cout << "wcs " WCS_VERSION " - power allocation in wireless control systems\n\n"
               "usage: wcs COMMAND [OPTIONS]\n       wcs COMMAND --help\n\ncommands:\n";
  for (const auto& c : wcs::app::Commands()) {
    std::string name = c.name;
    name.resize(std::max<std::size_t>(name.size() + 2, 14), ' ');  // long names are not cut
    std::cout << "  " << name << c.summary << "\n";
  }
  std::cout << "\nScenario files are described in docs/scenario-format.md.\n";
}

// Every message is one line of bounded length (docs/reliability.md): newlines are escaped and a
// message longer than kMaxMessage characters (an echoed expression of hundreds of KB) is cut.
constexpr std::size_t kMaxMessage = 1000;

std::string Bounded(const std::string& msg) {
  std::string out;
  for (char c : msg) {
    if (out.size() >= kMaxMessage) {
      out += "... (" + std::to_string(msg.size()) + " characters in all, cut)";
      break;
    }
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else out += c;
  }
  return out;
}

}  // namespace

namespace wcs::app {

int Main(int argc, char** argv) {
  // Policies whose factories read files (formats) are registered here, above the libraries.
  formats::RegisterDpPolicy(rl::PolicyRegistry::Global());
  const std::string first = argc > 1 ? argv[1] : "";
  if (argc < 2 || first == "--help" || first == "-h" || first == "help") {
    PrintHelp();
    return argc < 2 ? 2 : 0;
  }
  if (first == "--version") {
    std::cout << "wcs " WCS_VERSION "\n";
    return 0;
  }
  for (const auto& c : wcs::app::Commands()) {
    if (first != c.name) continue;
    try {
      // A bad WCS_SIMD_TARGET is bad input of every command, reported before any work.
      wcs::simd::Active();
      return c.run(wcs::app::Args(argv + 2, argv + argc));
    } catch (const wcs::InputError& e) {
      std::cerr << "wcs " << c.name << ": error: " << Bounded(e.what()) << "\n";
      return 2;
    } catch (const wcs::NumericalError& e) {
      std::cerr << "wcs " << c.name << ": numerical failure: " << Bounded(e.what()) << "\n";
      return 1;
    } catch (const std::exception& e) {
      std::cerr << "wcs " << c.name << ": failure: " << Bounded(e.what()) << "\n";
      return 1;
    }
  }
  std::cerr << "wcs: error: unknown command '" << first << "' (see: wcs --help)\n";
  return 2;
}

}  // namespace wcs::app

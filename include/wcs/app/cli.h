#pragma once
// The wcs command-line program as a function, so that a program of one's own can register
// allocation policies (wcs/rl/policy_registry.h) and then offer every wcs command with them:
//
//   int main(int argc, char** argv) {
//     wcs::rl::PolicyRegistry::Global().Register("round-robin", ...);
//     return wcs::app::Main(argc, argv);
//   }

namespace wcs::app {

/// Runs `wcs COMMAND [OPTIONS]` with argv[0] the program name. Returns the exit status: 0 on
/// success, 2 for bad input (one line on stderr naming the file, line and key), 1 for a
/// numerical or other failure.
int Main(int argc, char** argv);

}  // namespace wcs::app

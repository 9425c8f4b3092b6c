// libFuzzer target over the scenario loader: ParseScenario on arbitrary text, then BuildSystem
// (linearisation, ZOH discretisation, LQR) on whatever loads. Bad input must end in
// wcs::InputError; anything else (a crash, a sanitizer report, another exception escaping) is a
// bug. Build with -DWCS_FUZZ=ON (clang); run with scripts/fuzz.sh SECONDS.

#include <cstddef>
#include <cstdint>
#include <string>

#include "wcs/common/check.h"
#include "wcs/formats/scenario_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string resolved;
  try {
    const wcs::formats::LoadedScenario scenario = wcs::formats::ParseScenario(text, "fuzz.yaml");
    // Building thousands of plants is slow, not interesting: the loader accepts up to 1e5
    // generated plants, the harness builds systems of up to 64.
    if (scenario.spec.plants.size() > 64) return 0;
    const wcs::rl::System system = wcs::formats::BuildSystem(scenario);
    resolved = wcs::formats::ResolvedScenarioYaml(system.spec());
  } catch (const wcs::InputError&) {
    return 0;  // the expected outcome for bad input: a one-line message, exit status 2
  }
  // The resolved form of a scenario that loaded must load again (the documented round trip):
  // an exception here escapes and is reported as a crash.
  wcs::formats::ParseScenario(resolved, "resolved.yaml");
  return 0;
}

// libFuzzer target over the policy-file and checkpoint readers: the input is written as a
// policy file and read by LoadPolicy against a small fixed system, then written as a
// checkpoint.json and read by ReadCheckpoint. Bad input must end in wcs::InputError; anything
// else (a crash, a sanitizer report, another exception escaping, an out-of-memory kill) is a
// bug. Build with -DWCS_FUZZ=ON (clang); run with scripts/fuzz.sh SECONDS.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "wcs/common/check.h"
#include "wcs/formats/checkpoint.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"

namespace {

// Two scalar plants: the shape of tests/data/fuzz/policy-*.json and checkpoint-*.json.
const char* kScenario = R"(name: fuzz
sample_period: 0.1
power_budget: 3
plants:
  - {name: a, model: scalar, alpha: 1.2}
  - {name: b, model: scalar, alpha: 0.8}
)";

const wcs::rl::System& FuzzSystem() {
  static const wcs::rl::System system = wcs::formats::BuildSystem(wcs::formats::ParseScenario(kScenario, "fuzz.yaml"));
  return system;
}

const std::string& Dir() {
  static const std::string dir = [] {
    const std::string d = (std::filesystem::temp_directory_path() / ("wcs-fuzz-" + std::to_string(::getpid()))).string();
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void Write(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  std::fwrite(data, 1, size, f);
  std::fclose(f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string policy = Dir() + "/policy.json";
  Write(policy, data, size);
  try {
    const auto p = wcs::formats::LoadPolicy(policy, FuzzSystem(), /*allow_other_scenario=*/true, nullptr);
    // What loaded must write and load again.
    const std::string again = wcs::formats::PolicyJson(*p, {});
    Write(policy, reinterpret_cast<const std::uint8_t*>(again.data()), again.size());
    wcs::formats::LoadPolicy(policy, FuzzSystem(), true, nullptr);
  } catch (const wcs::InputError&) {
  }
  Write(wcs::formats::CheckpointPath(Dir()), data, size);
  try {
    const wcs::formats::TrainCheckpoint c = wcs::formats::ReadCheckpoint(Dir());
    wcs::formats::WriteCheckpoint(Dir(), c);
    wcs::formats::ReadCheckpoint(Dir());
  } catch (const wcs::InputError&) {
  }
  return 0;
}

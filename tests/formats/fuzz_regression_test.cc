// The libFuzzer target's property (fuzz/scenario_loader_fuzz.cc) on the stored inputs, in every
// build: each file of the seed corpus (scenarios/, tests/data/good, tests/data/bad) and each
// crash input kept in tests/data/fuzz either loads, builds and round-trips through its resolved
// YAML, or fails with wcs::InputError; nothing else may escape.

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/scenario_file.h"

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;

enum class Outcome { kLoaded, kInputError };

// Same steps as LLVMFuzzerTestOneInput; throws anything but InputError through.
Outcome Check(const std::string& text) {
  std::string resolved;
  try {
    const formats::LoadedScenario scenario = formats::ParseScenario(text, "fuzz.yaml");
    if (scenario.spec.plants.size() > 64) return Outcome::kLoaded;
    const rl::System system = formats::BuildSystem(scenario);
    resolved = formats::ResolvedScenarioYaml(system.spec());
  } catch (const InputError&) {
    return Outcome::kInputError;
  }
  const formats::LoadedScenario again = formats::ParseScenario(resolved, "resolved.yaml");
  EXPECT_EQ(formats::ResolvedScenarioYaml(formats::BuildSystem(again).spec()), resolved) << "the resolved form is a fixed point";
  return Outcome::kLoaded;
}

std::vector<std::string> Files(const std::string& dir) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') out.push_back(e.path().string());
  return out;
}

TEST(FuzzRegression, SeedCorpusAndKeptCrashInputsLoadOrFailWithInputErrorOnly) {
  int loaded = 0, rejected = 0;
  for (const std::string& dir : {SourcePath("scenarios"), TestDataPath("good"), TestDataPath("bad"), TestDataPath("fuzz")}) {
    for (const std::string& f : Files(dir)) {
      if (f.size() < 5 || f.substr(f.size() - 3) == ".md" || (f.substr(f.size() - 5) != ".yaml" && dir != TestDataPath("fuzz"))) continue;
      SCOPED_TRACE(f);
      Outcome o = Outcome::kInputError;
      EXPECT_NO_THROW(o = Check(ReadFile(f)));
      (o == Outcome::kLoaded ? loaded : rejected) += 1;
      if (dir == TestDataPath("bad")) {
        EXPECT_EQ(o, Outcome::kInputError) << "a bad file loaded";
      }
      if (dir == SourcePath("scenarios") || dir == TestDataPath("good")) {
        EXPECT_EQ(o, Outcome::kLoaded);
      }
    }
  }
  EXPECT_GE(loaded, 5);
  EXPECT_GE(rejected, 30);
}

}  // namespace
}  // namespace wcs::testing

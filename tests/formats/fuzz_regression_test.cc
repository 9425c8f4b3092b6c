// The libFuzzer target's property (fuzz/scenario_loader_fuzz.cc) on the stored inputs, in every
// build: each file of the seed corpus (scenarios/, tests/data/good, tests/data/bad) and each
// crash input kept in tests/data/fuzz either loads, builds and round-trips through its resolved
// YAML, or fails with wcs::InputError; nothing else may escape.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/checkpoint.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/formats/sweep_file.h"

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

// The properties of fuzz/policy_checkpoint_fuzz.cc and fuzz/sweep_file_fuzz.cc on their seed
// corpora and kept inputs: each file, read as a policy file (against the harness's two-plant
// system), as a checkpoint and as a sweep file, loads or fails with wcs::InputError only; what
// loads writes and loads again.
TEST(FuzzRegression, PolicyCheckpointAndSweepInputsLoadOrFailWithInputErrorOnly) {
  const rl::System system = formats::BuildSystem(formats::ParseScenario(R"(name: fuzz
sample_period: 0.1
power_budget: 3
plants:
  - {name: a, model: scalar, alpha: 1.2}
  - {name: b, model: scalar, alpha: 0.8}
)", "fuzz.yaml"));
  TempDir tmp;
  int policies = 0, checkpoints = 0, sweeps = 0, files = 0;
  std::vector<std::string> inputs;
  for (const std::string& dir : {TestDataPath("bad/policy"), TestDataPath("bad/round2"), TestDataPath("fuzz/policy-checkpoint"),
                                 TestDataPath("bad/sweeps"), TestDataPath("fuzz/sweep"), SourcePath("scenarios/sweeps")})
    for (const std::string& f : Files(dir))
      if (f.substr(f.size() - 4) != ".txt") inputs.push_back(f);
  for (const std::string& f : inputs) {
    SCOPED_TRACE(f);
    const std::string text = ReadFile(f);
    ++files;
    {
      std::ofstream(tmp / "policy.json", std::ios::trunc) << text;
      try {
        const auto p = formats::LoadPolicy(tmp / "policy.json", system, true, nullptr);
        std::ofstream(tmp / "policy.json", std::ios::trunc) << formats::PolicyJson(*p, {});
        EXPECT_NO_THROW(formats::LoadPolicy(tmp / "policy.json", system, true, nullptr));
        ++policies;
      } catch (const InputError&) {
      }
    }
    {
      std::ofstream(formats::CheckpointPath(tmp.path()), std::ios::trunc) << text;
      try {
        const formats::TrainCheckpoint c = formats::ReadCheckpoint(tmp.path());
        formats::WriteCheckpoint(tmp.path(), c);
        EXPECT_NO_THROW(formats::ReadCheckpoint(tmp.path()));
        ++checkpoints;
      } catch (const InputError&) {
      }
    }
    {
      // Sweep files name their base relative to themselves: read each where it is.
      try {
        formats::LoadSweep(f, {});
        ++sweeps;
      } catch (const InputError&) {
      }
    }
  }
  std::printf("[ measure  ] %d inputs: %d load as policy files, %d as checkpoints, %d as sweep files\n", files, policies,
              checkpoints, sweeps);
  EXPECT_GE(policies, 1);
  EXPECT_GE(checkpoints, 1);
  EXPECT_GE(sweeps, 2);
}

}  // namespace
}  // namespace wcs::testing

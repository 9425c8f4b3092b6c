// Every scenario in scenarios/ (the folder is listed when the test runs, so files added later are
// covered; subfolders are skipped) runs through `wcs simulate` and `wcs discretise` in a reduced
// size. And expression plants through the CLI in each dynamics mode, against the built-in model
// they rewrite: the same scenario with `model: pendulum` or `model: linear` must give the same
// costs on the same seed.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Quoted(const std::string& path) { return "'" + path + "'"; }

std::vector<std::string> ScenarioFiles() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(SourcePath("scenarios")))
    if (e.is_regular_file() && e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(ExampleScenarios, EveryScenarioSimulatesAndDiscretises) {
  const std::vector<std::string> files = ScenarioFiles();
  EXPECT_GE(files.size(), 11u);  // the core, expression and channel-model examples
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const CommandResult sim =
        RunWcs("simulate " + Quoted(f) + " --episodes 20 --horizon 5 --policy equal,control-aware --json");
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const json j = json::parse(sim.out)["policies"];
    ASSERT_TRUE(j.is_array());
    ASSERT_EQ(j.size(), 2u);
    for (const json& p : j) {
      ASSERT_TRUE(p["mean"].is_number()) << p.dump();
      const double mean = p["mean"].get<double>();
      EXPECT_TRUE(std::isfinite(mean) && mean >= 0) << p.dump();
    }
    const CommandResult dis = RunWcs("discretise " + Quoted(f));
    EXPECT_EQ(dis.exit_code, 0) << dis.err;
    EXPECT_FALSE(dis.out.empty());
  }
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

// Mean test cost of `policy` from `wcs simulate FILE --json`.
double MeanCost(const std::string& file, const std::string& policy) {
  const CommandResult r =
      RunWcs("simulate " + Quoted(file) + " --episodes 64 --horizon 20 --seed 3 --policy " + policy + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (r.exit_code != 0) return NAN;
  return json::parse(r.out)["policies"][0]["mean"].get<double>();
}

constexpr const char* kHead = R"yaml(sample_period: 0.05
dynamics: DYNAMICS
power_budget: 2.0
seed: 1
plant_defaults:
  controller: {Q: [1.0, 0.1], R: 0.1}
  process_noise: [1.0e-4, 1.0e-3]
  initial_state: [0.04, 0.04]
observation: {state_variance: 0.01, fading_variance: 0.1}
plants:
)yaml";

constexpr const char* kBuiltInPendulums = R"yaml(  - {name: a, model: pendulum, g: 9.81, length: 0.9, mass: 1.2, damping: 0.1}
  - {name: b, model: pendulum, g: 9.81, length: 1.4, mass: 0.8, damping: 0.05}
)yaml";

constexpr const char* kExpressionPendulums = R"yaml(  - generate:
      count: 2
      name: {list: [a, b]}
      model: expression
      states: [theta, omega]
      inputs: [torque]
      params: {g: 9.81, l: {list: [0.9, 1.4]}, m: {list: [1.2, 0.8]}, b: {list: [0.1, 0.05]}}
      f: [omega, "g/l*sin(theta) - b/(m*l^2)*omega + torque/(m*l^2)"]
)yaml";

TEST(ExampleScenarios, ExpressionPendulumsGiveTheBuiltInCostsInNonlinearAndLinearisedModes) {
  const TempDir dir;
  for (const char* mode : {"nonlinear", "linearised"}) {
    SCOPED_TRACE(mode);
    const std::string head = Replace(kHead, "DYNAMICS", mode);
    Write(dir / "builtin.yaml", head + kBuiltInPendulums);
    Write(dir / "expr.yaml", head + kExpressionPendulums);
    for (const char* policy : {"equal", "control-aware"}) {
      const double ref = MeanCost(dir / "builtin.yaml", policy);
      const double got = MeanCost(dir / "expr.yaml", policy);
      EXPECT_GT(ref, 0.0);
      // Same equations, seed and draws: the costs agree to the integrator's rounding.
      EXPECT_NEAR(got, ref, 1e-9 * ref) << policy;
    }
  }
}

TEST(ExampleScenarios, AffineExpressionsGiveTheLinearModelCostsInLinearMode) {
  const TempDir dir;
  const std::string head = Replace(Replace(kHead, "DYNAMICS", "linear"), "initial_state: [0.04, 0.04]",
                                   "initial_state: [0.04, 0.04]\n  cost: [1.0, 0.5]");
  Write(dir / "linear.yaml", head + "  - {name: osc, model: linear, Ac: [[0, 1], [-4, -0.4]], Bc: [[0, 0], [1, 0.5]],\n"
                                    "     controller: {Q: [1, 0.1], R: [0.1, 0.2]}}\n");
  // A damped oscillator with two inputs, and the same system as expressions about x* = [1, 0],
  // u* = [2, 4]: -4 (x - 1) - 0.4 v + (u1 - 2) + 0.5 (u2 - 4) = -4 x - 0.4 v + u1 + 0.5 u2.
  Write(dir / "expr.yaml", head + R"yaml(  - name: osc
    model: expression
    states: [x, v]
    inputs: [u1, u2]
    params: {k: 4, c: 0.4}
    f: [v, "-k*x - c*v + u1 + 0.5*u2"]
    operating_point: {x: [1, 0], u: [2, 4]}
    controller: {Q: [1, 0.1], R: [0.1, 0.2]}
)yaml");
  for (const char* policy : {"equal", "control-aware"}) {
    const double ref = MeanCost(dir / "linear.yaml", policy);
    const double got = MeanCost(dir / "expr.yaml", policy);
    EXPECT_GT(ref, 0.0);
    // Costs are of x - x*, so shifting the operating point changes nothing; (A, B) from central
    // differences of affine expressions are exact to ~1e-10.
    EXPECT_NEAR(got, ref, 1e-7 * ref) << policy;
  }
}

}  // namespace
}  // namespace wcs::testing

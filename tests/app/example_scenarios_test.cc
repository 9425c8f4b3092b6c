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
    // A scenario with fewer channels than plants refuses the baselines that power every plant.
    std::ifstream in(f);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool scheduled = text.find("\nchannel:\n  channels:") != std::string::npos;
    const std::string policies = scheduled ? "round-robin,largest-x-first" : "equal,control-aware";
    const CommandResult sim =
        RunWcs("simulate " + Quoted(f) + " --episodes 20 --horizon 5 --policy " + policies + " --json");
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

// scheduling-20x4: the three scheduling baselines run, largest-x-first and max-weight beat
// round-robin (paired, on common random numbers), and equal is refused with exit 2.
TEST(ExampleScenarios, SchedulingExampleRunsTheSchedulingBaselinesAndRefusesEqual) {
  const std::string f = Quoted(SourcePath("scenarios/scheduling-20x4.yaml"));
  const CommandResult sim =
      RunWcs("simulate " + f + " --episodes 300 --horizon 40 --policy round-robin,largest-x-first,max-weight --json");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const json j = json::parse(sim.out)["policies"];
  ASSERT_EQ(j.size(), 3u);
  const double rr = j[0]["mean"].get<double>(), lf = j[1]["mean"].get<double>(), mw = j[2]["mean"].get<double>();
  EXPECT_LT(lf, rr);
  EXPECT_LT(mw, rr);
  const CommandResult eq = RunWcs("simulate " + f + " --episodes 20 --policy equal");
  EXPECT_EQ(eq.exit_code, 2);
  EXPECT_NE(eq.err.find("channel.channels = 4"), std::string::npos) << eq.err;
}

// The learned scheduling policy (the scenario's learner: section, 200 iterations, about 16 s of
// CPU) beats round-robin and largest-x-first on scheduling-20x4: the paired 95% interval of each
// one's cost ratio to the learned policy lies above 1 (docs/scheduling.md has the figures).
TEST(ExampleScenarios, LearnedSchedulingBeatsRoundRobinAndLargestFirstOnPairedIntervals) {
  TempDir tmp;
  const std::string f = Quoted(SourcePath("scenarios/scheduling-20x4.yaml"));
  const CommandResult train = RunWcs("train " + f + " --threads 2 --quiet --out " + Quoted(tmp / "t"));
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const CommandResult ev = RunWcs("evaluate " + f + " --policy-file " + Quoted(tmp / "t/policy.json") +
                                  " --policy round-robin,largest-x-first --episodes 1000 --threads 2 --json");
  ASSERT_EQ(ev.exit_code, 0) << ev.err;
  const json j = json::parse(ev.out)["policies"];
  ASSERT_EQ(j.size(), 3u);
  for (int k = 1; k <= 2; ++k) {
    SCOPED_TRACE(j[k]["policy"].get<std::string>());
    EXPECT_GT(j[k]["paired"]["ratio_ci"][0].get<double>(), 1.0) << j[k]["paired"].dump();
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

// The control side's examples (docs/model.md, "Control-side options"): each runs, and its
// option changes the result against the same scenario with the option off, on the same seed.
json SimulateJson(const std::string& file, const std::string& extra) {
  const CommandResult r = RunWcs("simulate " + Quoted(file) + " --episodes 64 --horizon 20 --seed 3 --policy equal,control-aware --json" + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.exit_code == 0 ? json::parse(r.out)["policies"] : json::array();
}

TEST(ExampleScenarios, ControlSideExamplesShowTheirOption) {
  const json sat = SimulateJson(SourcePath("scenarios/input-saturation.yaml"), "");
  ASSERT_EQ(sat.size(), 2u);
  for (const json& p : sat) {
    ASSERT_TRUE(p.contains("saturation")) << p.dump();
    EXPECT_EQ(p["saturation"]["applied"].get<long long>(), 64 * 20 * 4);
    EXPECT_GT(p["saturation"]["clipped"].get<long long>(), 0);
  }
  const json kalman = SimulateJson(SourcePath("scenarios/kalman-estimator.yaml"), "");
  const json raw = SimulateJson(SourcePath("scenarios/kalman-estimator.yaml"), " --set observation.estimator=none");
  const json delayed = SimulateJson(SourcePath("scenarios/packet-delay.yaml"), "");
  const json prompt = SimulateJson(SourcePath("scenarios/packet-delay.yaml"), " --set channel.delay=0");
  ASSERT_EQ(kalman.size(), 2u);
  ASSERT_EQ(raw.size(), 2u);
  ASSERT_EQ(delayed.size(), 2u);
  ASSERT_EQ(prompt.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NE(kalman[k]["mean"].get<double>(), raw[k]["mean"].get<double>());
    EXPECT_EQ(delayed[k]["diverged"].get<int>(), 0);
    // A delayed input is older: on the same draws it costs more (a large effect, 64 episodes).
    EXPECT_GT(delayed[k]["mean"].get<double>(), prompt[k]["mean"].get<double>());
    EXPECT_FALSE(raw[k].contains("saturation"));
  }
}

}  // namespace
}  // namespace wcs::testing

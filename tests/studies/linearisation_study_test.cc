// The linearisation-error study: the order of the trajectory error in the amplitude against theory,
// its loops against rl::Simulate, a linear plant (where both modes must agree to the integrator's
// tolerance), the validity-region fraction against the initial draws, thread invariance, and the
// command line.

#include "wcs/studies/linearisation_study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/plants/plant.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/simulate.h"

namespace wcs::studies {
namespace {

using rl::Matrix;
using rl::Vector;

constexpr double kHalfPi = 1.5707963267948966;

// A pendulum regulated about theta* != 0, held there by the constant torque that balances gravity:
// omega' = 0 at theta* needs tau* = -m g l sin(theta*). The built-in pendulum's operating point is
// upright; SetOperatingPoint is the Plant interface's hook for another one.
class TiltedPendulum : public plants::PendulumPlant {
 public:
  TiltedPendulum(plants::PendulumParams p, double theta0) : PendulumPlant(p) {
    Vector x(2), u(1);
    x << theta0, 0.0;
    u << -p.mass * p.g * p.length * std::sin(theta0);
    SetOperatingPoint(x, u);
  }
};

rl::PlantSpec PendulumSpec(const std::string& name, std::shared_ptr<const plants::Plant> plant) {
  rl::PlantSpec p;
  p.name = name;
  p.plant = std::move(plant);
  p.controller_Q = Vector::Map(std::vector<double>{1.0, 0.1}.data(), 2).asDiagonal();
  p.controller_R = Matrix::Constant(1, 1, 0.1);
  p.process_noise = Vector::Map(std::vector<double>{1e-4, 1e-3}.data(), 2).asDiagonal();
  p.initial_covariance = Matrix::Identity(2, 2) * 0.01;  // sigma_ref = 0.1
  p.cost_Q = Vector::Map(std::vector<double>{1.0, 0.1}.data(), 2).asDiagonal();
  return p;
}

// Two pendulums of different lengths, upright or tilted, Ts = 0.05 s, tight CVODE tolerances so
// that integration error (~1e-12) stays far below the smallest linearisation error measured.
rl::ScenarioSpec PendulumScenario(double theta0) {
  rl::ScenarioSpec s;
  s.name = theta0 == 0.0 ? "pendulum-upright" : "pendulum-tilted";
  s.sample_period = 0.05;
  s.dynamics = rl::Dynamics::kNonlinear;
  s.p_max = 2.0;
  for (int i = 0; i < 2; ++i) {
    plants::PendulumParams p;
    p.length = 0.8 + 0.4 * i;
    std::shared_ptr<const plants::Plant> plant;
    if (theta0 == 0.0) plant = std::make_shared<plants::PendulumPlant>(p);
    else plant = std::make_shared<TiltedPendulum>(p, theta0);
    s.plants.push_back(PendulumSpec("pend" + std::to_string(i + 1), plant));
  }
  s.integrator.rtol = 1e-12;
  s.integrator.atol = 1e-14;
  s.integrator.max_steps = 100000;
  return s;
}

StudyOptions SmallOptions() {
  StudyOptions o;
  o.episodes = 16;
  o.horizon = 20;  // 1 s
  o.seed = 7;
  o.threads = 1;
  return o;
}

// ---------------------------------------------------------------------------------------------
// Order of the trajectory error.
//
// With no process noise and the `equal` allocation (the same powers in both loops, so with common
// random numbers the same packets arrive), the two loops differ by the linearisation alone. From
// x0 = x* + a d the nonlinear closed loop is x(t) = x* + a x1(t) + a^2 x2(t) + a^3 x3(t) + ...,
// and the linearised one reproduces a x1 exactly, so the error is O(a^2). About the upright
// equilibrium the pendulum is odd, f(x* - d, u* - v) = -f(x* + d, u* + v) (sin is odd), so the
// trajectory from -a d is the mirror of that from a d, every even term vanishes and the error is
// O(a^3). Held tilted at theta* = 0.4 rad, sin has an even Taylor term about theta*
// (-sin(theta*) d^2 / 2), so the error is O(a^2). The slope of log(error) on log(a) is fitted by
// least squares over a = 0.2 .. 0.025 rad; higher-order terms bias it by a few hundredths, so
// +-0.2 separates the orders cleanly.
constexpr double kOrderTol = 0.2;

struct OrderCase {
  std::string name;
  double theta0;
  double expected_order;
};

void PrintTo(const OrderCase& c, std::ostream* os) { *os << c.name; }

class StudyErrorOrder : public ::testing::TestWithParam<OrderCase> {};

TEST_P(StudyErrorOrder, TrajectoryErrorShrinksWithThePredictedPowerOfTheAmplitude) {
  const OrderCase& c = GetParam();
  const rl::ScenarioSpec spec = PendulumScenario(c.theta0);
  const rl::System system(spec);
  const auto equal = rl::MakePolicy("equal", system);
  StudyOptions o = SmallOptions();
  o.amplitudes = {0.2, 0.1, 0.05, 0.025};
  o.noise_scales = {0.0};
  const std::vector<StudyPoint> points = StudyLinearisationError(spec, *equal, ValidityRegion{}, o);
  ASSERT_EQ(points.size(), 4u);
  std::vector<double> a, rms, mx;
  for (const StudyPoint& p : points) {
    EXPECT_EQ(p.excluded, 0);
    EXPECT_EQ(p.packet_disagreement, 0.0) << "equal allocation: the packets must be the same in both loops";
    EXPECT_GT(p.rms_error, 1e-9) << "error too small to be above integrator noise at a = " << p.amplitude;
    a.push_back(p.amplitude);
    rms.push_back(p.rms_error);
    mx.push_back(p.max_error);
    std::printf("[ measure  ] %s: a = %.3f  RMS %.4e  max %.4e  relative cost gap %.3e\n", c.name.c_str(), p.amplitude,
                p.rms_error, p.max_error, p.relative_gap);
  }
  const double slope_rms = LogLogSlope(a, rms, 0.0, 1.0), slope_max = LogLogSlope(a, mx, 0.0, 1.0);
  std::printf("[ measure  ] %s: fitted order RMS %.4f, max %.4f (expected %.0f)\n", c.name.c_str(), slope_rms, slope_max,
              c.expected_order);
  EXPECT_NEAR(slope_rms, c.expected_order, kOrderTol);
  EXPECT_NEAR(slope_max, c.expected_order, kOrderTol);
}

INSTANTIATE_TEST_SUITE_P(Pendulum, StudyErrorOrder,
                         ::testing::Values(OrderCase{"UprightOddSymmetricCubic", 0.0, 3.0},
                                           OrderCase{"TiltedQuadratic", 0.4, 2.0}),
                         [](const ::testing::TestParamInfo<OrderCase>& param_info) { return param_info.param.name; });

// ---------------------------------------------------------------------------------------------

// At a = sigma_ref the study's x0 is the scenario's own draw, so each loop must give exactly the
// per-episode costs of rl::Simulate on that mode's System (a second implementation of the loop).
TEST(LinearisationStudy, LoopsAgreeWithSimulateAtTheScenariosOwnInitialState) {
  rl::ScenarioSpec spec = PendulumScenario(0.0);
  spec.integrator = plants::IntegratorOptions{};
  const rl::System nl(StudyVariant(spec, rl::Dynamics::kNonlinear, 1.0));
  const rl::System lin(StudyVariant(spec, rl::Dynamics::kLinearised, 1.0));
  const auto heuristic = rl::MakePolicy("control-aware", nl);
  StudyOptions o = SmallOptions();
  o.episodes = 40;
  o.amplitudes = {InitialScaleReference(nl)};
  const StudyPoint p = StudyLinearisationError(spec, *heuristic, DefaultValidityRegion(nl), o).front();
  rl::SimulationOptions so;
  so.episodes = o.episodes;
  so.horizon = o.horizon;
  so.seed = o.seed;
  const rl::CostSummary s_nl = rl::Summarise(rl::Simulate(nl, *heuristic, so).cost, std::vector<unsigned char>(40, 0));
  const rl::CostSummary s_lin = rl::Summarise(rl::Simulate(lin, *heuristic, so).cost, std::vector<unsigned char>(40, 0));
  EXPECT_EQ(p.excluded, 0);
  EXPECT_NEAR(p.cost_nonlinear.mean, s_nl.mean, 1e-12 * s_nl.mean);
  EXPECT_NEAR(p.cost_nonlinear.std_error, s_nl.std_error, 1e-9 * s_nl.std_error);
  EXPECT_NEAR(p.cost_linearised.mean, s_lin.mean, 1e-12 * s_lin.mean);
  EXPECT_NEAR(p.relative_gap, s_nl.mean / s_lin.mean - 1.0, 1e-12);
  // Evaluating one system alone gives the same costs too.
  const AmplitudeEvaluation ev = EvaluateAtAmplitude(nl, *heuristic, ValidityRegion{}, o.amplitudes[0], o);
  EXPECT_NEAR(ev.cost.mean(), s_nl.mean, 1e-12 * s_nl.mean);
}

// A linear plant in "nonlinear" mode is integrated by CVODE and in "linearised" mode stepped with
// its exact discretisation (matrix exponential route); the two agree to the integrator tolerance
// (rtol 1e-10 over 20 steps), whatever the amplitude and the noise.
TEST(LinearisationStudy, LinearPlantGivesTheSameTrajectoriesInBothModes) {
  rl::ScenarioSpec spec;
  spec.sample_period = 0.1;
  spec.p_max = 2.0;
  for (int i = 0; i < 2; ++i) {
    rl::PlantSpec p;
    p.name = "scalar" + std::to_string(i);
    p.plant = std::make_shared<plants::ScalarPlant>(0.5 + i, 1.0);
    p.controller_Q = Matrix::Constant(1, 1, 1.0);
    p.controller_R = Matrix::Constant(1, 1, 0.1);
    p.process_noise = Matrix::Constant(1, 1, 1.0);
    p.initial_covariance = Matrix::Constant(1, 1, 1.0);
    p.cost_Q = Matrix::Constant(1, 1, 1.0);
    spec.plants.push_back(p);
  }
  spec.integrator.rtol = 1e-10;
  spec.integrator.atol = 1e-12;
  const rl::System system(StudyVariant(spec, rl::Dynamics::kNonlinear, 1.0));
  const auto heuristic = rl::MakePolicy("control-aware", system);
  StudyOptions o = SmallOptions();
  o.amplitudes = {0.1, 10.0};
  o.noise_scales = {0.0, 1.0};
  for (const StudyPoint& p : StudyLinearisationError(spec, *heuristic, ValidityRegion{}, o)) {
    // States here are O(1..10); 1e-6 absolute is ~1e4 times the requested tolerance.
    EXPECT_LT(p.max_error, 1e-6 * std::max(1.0, p.amplitude)) << "a = " << p.amplitude << ", s = " << p.noise_scale;
    EXPECT_LT(std::abs(p.relative_gap), 1e-6);
    EXPECT_EQ(p.packet_disagreement, 0.0);
  }
}

// The fraction of episodes leaving |theta| <= pi/2: zero for small amplitudes, and at a = 1.5 rad
// at least the fraction of initial angles already outside (k = 0 counts), which is
// Binomial(N, P(|N(0, 1.5^2)| > pi/2) = 0.2949) -- counted here from the environment's own draws
// and checked against that probability within 4 standard errors.
TEST(LinearisationStudy, ValidityFractionIsZeroInsideAndPositiveBeyondTheRegion) {
  rl::ScenarioSpec spec = PendulumScenario(0.0);
  spec.integrator = plants::IntegratorOptions{};
  const rl::System nl(StudyVariant(spec, rl::Dynamics::kNonlinear, 1.0));
  const auto heuristic = rl::MakePolicy("control-aware", nl);
  const ValidityRegion region = ParseValidityRegion("--validity", "x0:1.5707963267948966", nl);
  ASSERT_EQ(region.bounds.size(), 2u);
  StudyOptions o = SmallOptions();
  o.episodes = 200;
  o.horizon = 10;
  o.amplitudes = {0.05, 1.5};
  const std::vector<StudyPoint> points = StudyLinearisationError(spec, *heuristic, region, o);
  EXPECT_EQ(points[0].left_nonlinear, 0.0);
  EXPECT_EQ(points[0].left_linearised, 0.0);

  rl::Environment env(nl, o.episodes);
  const Vector scale = Vector::Constant(o.episodes, 1.5 / InitialScaleReference(nl));
  env.Reset(o.seed, 0, o.episodes, &scale);
  int outside = 0;
  for (int e = 0; e < o.episodes; ++e) {
    const bool out = std::abs(env.x()(0, e)) > kHalfPi || std::abs(env.x()(2, e)) > kHalfPi;
    outside += out ? 1 : 0;
  }
  const double f0 = static_cast<double>(outside) / o.episodes;
  // Either of two independent angles N(0, 1.5^2) beyond pi/2: 1 - (1 - 0.2949)^2 = 0.5029.
  const double p_either = 1.0 - std::pow(1.0 - std::erfc(kHalfPi / (1.5 * std::sqrt(2.0))), 2);
  EXPECT_NEAR(f0, p_either, 4.0 * std::sqrt(p_either * (1 - p_either) / o.episodes));
  EXPECT_GE(points[1].left_nonlinear, f0);
  EXPECT_GE(points[1].left_linearised, f0);
  EXPECT_GT(points[1].left_nonlinear, 0.3);
}

TEST(LinearisationStudy, ResultsDoNotDependOnTheThreadCount) {
  rl::ScenarioSpec spec = PendulumScenario(0.0);
  spec.integrator = plants::IntegratorOptions{};
  const rl::System nl(spec);
  const auto heuristic = rl::MakePolicy("control-aware", nl);
  StudyOptions o = SmallOptions();
  o.episodes = 300;  // three chunks
  o.horizon = 5;
  o.amplitudes = {0.3};
  const StudyPoint one = StudyLinearisationError(spec, *heuristic, DefaultValidityRegion(nl), o).front();
  o.threads = 2;
  const StudyPoint two = StudyLinearisationError(spec, *heuristic, DefaultValidityRegion(nl), o).front();
  EXPECT_EQ(StudyCsv({one}), StudyCsv({two}));
}

TEST(LinearisationStudy, SharedAllocationRemovesPacketDisagreements) {
  rl::ScenarioSpec spec = PendulumScenario(0.0);
  spec.integrator = plants::IntegratorOptions{};
  const rl::System nl(spec);
  const auto heuristic = rl::MakePolicy("control-aware", nl);
  StudyOptions o = SmallOptions();
  o.episodes = 64;
  o.amplitudes = {0.8};
  const StudyPoint own = StudyLinearisationError(spec, *heuristic, ValidityRegion{}, o).front();
  o.allocation = AllocationCoupling::kShared;
  const StudyPoint shared = StudyLinearisationError(spec, *heuristic, ValidityRegion{}, o).front();
  EXPECT_GT(own.packet_disagreement, 0.0) << "state-dependent powers differ between the loops at a = 0.8 rad";
  EXPECT_EQ(shared.packet_disagreement, 0.0);
}

TEST(LinearisationStudy, RelativeGapAndSlopeAgainstClosedForms) {
  Vector a(4), b(4);
  b << 1, 2, 3, 4;
  a = 3.0 * b;
  const PairedGap g = RelativeGap(a, b, std::vector<unsigned char>(4, 0));
  EXPECT_DOUBLE_EQ(g.gap, 2.0);
  EXPECT_NEAR(g.std_error, 0.0, 1e-15);
  // Excluding an episode removes it from both means.
  a[3] = 100.0;
  EXPECT_DOUBLE_EQ(RelativeGap(a, b, {0, 0, 0, 1}).gap, 2.0);
  const std::vector<double> x = {0.01, 0.02, 0.04, 0.08, 1.0};
  std::vector<double> y;
  for (double v : x) y.push_back(5.0 * v * v * v);
  EXPECT_NEAR(LogLogSlope(x, y, 0.0, 0.1), 3.0, 1e-12);
  y.back() = 1.0;  // outside [0, 0.1]: ignored
  EXPECT_NEAR(LogLogSlope(x, y, 0.0, 0.1), 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(LogLogSlope(x, y, 0.5, 0.9)));
}

TEST(LinearisationStudy, BadValidityRegionsNameTheEntry) {
  const rl::System nl(PendulumScenario(0.0));
  auto message = [&](const std::string& text) {
    try {
      ParseValidityRegion("--validity", text, nl);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("x5:1").find("no plant has a state entry x5"), std::string::npos) << message("x5:1");
  EXPECT_NE(message("pend9.x0:1").find("no plant named 'pend9'"), std::string::npos);
  EXPECT_NE(message("pend1.x2:1").find("plant pend1 has 2 state entries"), std::string::npos);
  EXPECT_NE(message("x0:-1").find("expected a bound > 0"), std::string::npos);
  EXPECT_NE(message("x0").find("no ':BOUND'"), std::string::npos);
  EXPECT_NE(message("theta:1").find("is not a state entry"), std::string::npos);
  const ValidityRegion one = ParseValidityRegion("--validity", "pend2.x1:3", nl);
  ASSERT_EQ(one.bounds.size(), 1u);
  EXPECT_EQ(one.bounds[0].plant, 1);
  EXPECT_EQ(one.bounds[0].entry, 1);
}

// ---------------------------------------------------------------------------------------------
// The command.

using wcs::testing::RunWcs;
using wcs::testing::SourcePath;
using wcs::testing::TempDir;

TEST(LinearisationStudyCommand, WritesTheStudyTheCrossCheckAndTheFigure) {
  TempDir dir;
  const std::string out = dir / "study";
  // The example scenario with a short pre-training (the tuned learner's 2000 iterations would
  // dominate the test's time).
  const std::string scenario = dir / "pendulum.yaml";
  {
    std::ofstream f(scenario);
    f << wcs::testing::ReadFile(SourcePath("scenarios/pendulum-nonlinear.yaml")) << "\nlearner: {pretrain_iterations: 20}\n";
  }
  const auto r = RunWcs("linearisation-study '" + scenario +
                        "' --amplitudes 0.1,0.4 --noise-scale 0,1 --episodes 16 --horizon 10 --iterations 2 "
                        "--train-episodes 8 --train-horizon 5 --hidden 8 --threads 2 --crosscheck --quiet --out '" + out + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string study = wcs::testing::ReadFile(out + "/study.csv");
  int lines = 0;
  for (char ch : study) lines += ch == '\n';
  EXPECT_EQ(lines, 1 + 4) << study;  // header + 2 amplitudes x 2 noise scales
  const std::string cross = wcs::testing::ReadFile(out + "/crosscheck.csv");
  EXPECT_NE(cross.find("trained-linearised"), std::string::npos);
  EXPECT_NE(cross.find("trained-nonlinear"), std::string::npos);
  EXPECT_NE(cross.find("control-aware"), std::string::npos);
  const std::string summary = wcs::testing::ReadFile(out + "/summary.json");
  EXPECT_NE(summary.find("\"seed\": 1"), std::string::npos);
  EXPECT_NE(summary.find("\"resolved_scenario\""), std::string::npos);
  EXPECT_NE(summary.find("\"wcs_version\""), std::string::npos);
  EXPECT_FALSE(wcs::testing::ReadFile(out + "/train-linearised/policy.json").empty());
  // A rerun into the same directory is refused unless --force: the earlier result is kept.
  const auto again = RunWcs("linearisation-study '" + SourcePath("scenarios/pendulum-nonlinear.yaml") +
                            "' --amplitudes 0.1 --episodes 4 --horizon 2 --no-crosscheck --quiet --out '" + out + "'");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_EQ(wcs::testing::ReadFile(out + "/study.csv"), study);
}

struct BadFlag {
  std::string name, args, expect;
};

void PrintTo(const BadFlag& b, std::ostream* os) { *os << b.args; }

class LinearisationStudyBadInput : public ::testing::TestWithParam<BadFlag> {};

TEST_P(LinearisationStudyBadInput, ExitsWithStatusTwoAndOneLineNamingTheProblem) {
  TempDir dir;
  const BadFlag& b = GetParam();
  std::string args = b.args;
  const std::string key = "SCENARIO";
  if (args.find(key) != std::string::npos)
    args.replace(args.find(key), key.size(), "'" + SourcePath("scenarios/pendulum-nonlinear.yaml") + "'");
  const auto r = RunWcs("linearisation-study " + args + " --out '" + (dir / "out") + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(b.expect), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(wcs::testing::ReadFile(dir / "out/study.csv").empty()) << "nothing may be written";
}

INSTANTIATE_TEST_SUITE_P(
    Flags, LinearisationStudyBadInput,
    ::testing::Values(
        BadFlag{"NegativeAmplitude", "SCENARIO --amplitudes 0.1,-2", "every amplitude must be finite and > 0"},
        BadFlag{"AmplitudeNotANumber", "SCENARIO --amplitudes 0.1,abc", "--amplitudes: expected a comma-separated list"},
        BadFlag{"NegativeNoiseScale", "SCENARIO --amplitudes 0.1 --noise-scale -1", "every scale must be finite and >= 0"},
        BadFlag{"ValidityUnknownPlant", "SCENARIO --amplitudes 0.1 --validity pend9.x0:1", "no plant named 'pend9'"},
        BadFlag{"UnknownAllocation", "SCENARIO --amplitudes 0.1 --allocation both", "--allocation: expected own or shared"},
        BadFlag{"UnknownPolicy", "SCENARIO --amplitudes 0.1 --policy nope", "nope"},
        BadFlag{"TrainAmplitudesReversed", "SCENARIO --amplitudes 0.1 --train-amplitudes 2,1", "--train-amplitudes: expected LO,HI"},
        BadFlag{"NegativeIterations", "SCENARIO --amplitudes 0.1 --iterations -3", "--iterations"},
        BadFlag{"LinearScenario", "'" WCS_SOURCE_DIR "/scenarios/paper-clean.yaml' --amplitudes 0.1", "every plant is linear"}),
    [](const ::testing::TestParamInfo<BadFlag>& param_info) { return param_info.param.name; });

}  // namespace
}  // namespace wcs::studies

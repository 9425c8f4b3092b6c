// Scenario files: the example scenarios load with the constants of docs/model.md, generate rules
// give the right values, the resolved YAML round-trips, and every file of the bad-input corpus
// (tests/data/bad) fails with one line "FILE:LINE: ..." naming the expected key.

#include "wcs/formats/scenario_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/plants/expression_plant.h"
#include "wcs/plants/plant.h"

namespace wcs::formats {
namespace {

using Eigen::MatrixXd;
using wcs::testing::ReadFile;
using wcs::testing::SourcePath;
using wcs::testing::TestDataPath;
using wcs::testing::YamlBlocks;

const std::vector<std::string> kExampleScenarios = {
    "scenarios/paper-clean.yaml", "scenarios/paper-noisy.yaml", "scenarios/pendulum-linearised.yaml",
    "scenarios/pendulum-nonlinear.yaml", "scenarios/pendulum-expression.yaml", "scenarios/heterogeneous-mix.yaml"};

MatrixXd M1(double v) { return MatrixXd::Constant(1, 1, v); }

// The message of the InputError that `f` throws ("" if it throws none).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Spec comparison

void ExpectPlantModelEqual(const plants::Plant& a, const plants::Plant& b, const std::string& name) {
  SCOPED_TRACE("plant " + name);
  ASSERT_EQ(a.model(), b.model());
  if (const auto* sa = dynamic_cast<const plants::ScalarPlant*>(&a)) {
    const auto* sb = dynamic_cast<const plants::ScalarPlant*>(&b);
    ASSERT_NE(sb, nullptr);
    EXPECT_EQ(sa->alpha(), sb->alpha());
    EXPECT_EQ(sa->beta(), sb->beta());
  } else if (const auto* la = dynamic_cast<const plants::LinearPlant*>(&a)) {
    const auto* lb = dynamic_cast<const plants::LinearPlant*>(&b);
    ASSERT_NE(lb, nullptr);
    EXPECT_EQ(la->Ac(), lb->Ac());
    EXPECT_EQ(la->Bc(), lb->Bc());
  } else if (const auto* pa = dynamic_cast<const plants::PendulumPlant*>(&a)) {
    const auto* pb = dynamic_cast<const plants::PendulumPlant*>(&b);
    ASSERT_NE(pb, nullptr);
    EXPECT_EQ(pa->params().g, pb->params().g);
    EXPECT_EQ(pa->params().length, pb->params().length);
    EXPECT_EQ(pa->params().mass, pb->params().mass);
    EXPECT_EQ(pa->params().damping, pb->params().damping);
  } else if (const auto* ca = dynamic_cast<const plants::CartPolePlant*>(&a)) {
    const auto* cb = dynamic_cast<const plants::CartPolePlant*>(&b);
    ASSERT_NE(cb, nullptr);
    EXPECT_EQ(ca->params().g, cb->params().g);
    EXPECT_EQ(ca->params().cart_mass, cb->params().cart_mass);
    EXPECT_EQ(ca->params().pole_mass, cb->params().pole_mass);
    EXPECT_EQ(ca->params().half_length, cb->params().half_length);
  } else if (const auto* ea = dynamic_cast<const plants::ExpressionPlant*>(&a)) {
    const auto* eb = dynamic_cast<const plants::ExpressionPlant*>(&b);
    ASSERT_NE(eb, nullptr);
    EXPECT_TRUE(ea->expressions() == eb->expressions());
    EXPECT_EQ(ea->expressions().f, eb->expressions().f);
    EXPECT_EQ(ea->expressions().params, eb->expressions().params);
    EXPECT_EQ(ea->x_op(), eb->x_op());
    EXPECT_EQ(ea->u_op(), eb->u_op());
  } else {
    FAIL() << "unexpected plant type " << a.model();
  }
}

void ExpectSpecEqual(const rl::ScenarioSpec& a, const rl::ScenarioSpec& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.sample_period, b.sample_period);
  EXPECT_EQ(a.dynamics, b.dynamics);
  EXPECT_EQ(a.p_max, b.p_max);
  EXPECT_EQ(a.observation_state_variance, b.observation_state_variance);
  EXPECT_EQ(a.observation_fading_variance, b.observation_fading_variance);
  EXPECT_EQ(a.controller_uses_observation, b.controller_uses_observation);
  EXPECT_EQ(a.loss_action, b.loss_action);
  EXPECT_EQ(a.discount, b.discount);
  EXPECT_EQ(a.train_episodes, b.train_episodes);
  EXPECT_EQ(a.train_horizon, b.train_horizon);
  EXPECT_EQ(a.test_episodes, b.test_episodes);
  EXPECT_EQ(a.test_horizon, b.test_horizon);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.integrator.rtol, b.integrator.rtol);
  EXPECT_EQ(a.integrator.atol, b.integrator.atol);
  EXPECT_EQ(a.integrator.max_steps, b.integrator.max_steps);
  EXPECT_EQ(a.integrator.method, b.integrator.method);
  ASSERT_EQ(a.plants.size(), b.plants.size());
  for (std::size_t i = 0; i < a.plants.size(); ++i) {
    const rl::PlantSpec& pa = a.plants[i];
    const rl::PlantSpec& pb = b.plants[i];
    SCOPED_TRACE("plant " + pa.name);
    EXPECT_EQ(pa.name, pb.name);
    ExpectPlantModelEqual(*pa.plant, *pb.plant, pa.name);
    EXPECT_EQ(pa.controller_Q, pb.controller_Q);
    EXPECT_EQ(pa.controller_R, pb.controller_R);
    ASSERT_EQ(pa.K.has_value(), pb.K.has_value());
    if (pa.K) {
      EXPECT_EQ(*pa.K, *pb.K);
    }
    EXPECT_EQ(pa.process_noise, pb.process_noise);
    EXPECT_EQ(pa.initial_covariance, pb.initial_covariance);
    EXPECT_EQ(pa.cost_Q, pb.cost_Q);
    EXPECT_EQ(pa.fading_rate, pb.fading_rate);
  }
}

// ---------------------------------------------------------------------------------------------
// The example scenarios carry exactly the constants of docs/model.md.

void ExpectPaperPlants(const rl::ScenarioSpec& spec, const std::vector<double>& alpha) {
  ASSERT_EQ(spec.plants.size(), alpha.size());
  for (std::size_t i = 0; i < alpha.size(); ++i) {
    const rl::PlantSpec& p = spec.plants[i];
    SCOPED_TRACE(p.name);
    EXPECT_EQ(p.name, "p" + std::to_string(i + 1));
    const auto* s = dynamic_cast<const plants::ScalarPlant*>(p.plant.get());
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->alpha(), alpha[i]);  // exactly numpy.linspace(0.5, 2.0, m)
    EXPECT_EQ(s->beta(), 1.0);
    EXPECT_EQ(p.controller_Q, M1(1.0));
    EXPECT_EQ(p.controller_R, M1(0.1));
    EXPECT_FALSE(p.K.has_value());
    EXPECT_EQ(p.process_noise, M1(1.0));
    EXPECT_EQ(p.initial_covariance, M1(1.0));
    EXPECT_EQ(p.cost_Q, M1(1.0));
    EXPECT_EQ(p.fading_rate, 1.0);
  }
}

TEST(ScenarioIo, PaperNoisyHasTheConstantsOfTheModel) {
  const LoadedScenario sc = LoadScenario(SourcePath("scenarios/paper-noisy.yaml"));
  const rl::ScenarioSpec& s = sc.spec;
  EXPECT_EQ(s.name, "paper-noisy");
  EXPECT_EQ(s.sample_period, 0.1);
  EXPECT_EQ(s.dynamics, rl::Dynamics::kLinear);
  EXPECT_EQ(s.p_max, 3.0);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.observation_state_variance, 0.4);
  EXPECT_EQ(s.observation_fading_variance, 0.4);
  EXPECT_FALSE(s.controller_uses_observation);
  EXPECT_EQ(s.loss_action, rl::LossAction::kOperatingPoint);
  EXPECT_EQ(s.discount, 0.95);
  EXPECT_EQ(s.train_episodes, 300);
  EXPECT_EQ(s.train_horizon, 10);
  EXPECT_EQ(s.test_horizon, 40);
  ExpectPaperPlants(s, {0.5, 0.6666666666666666, 0.8333333333333333, 1.0, 1.1666666666666665,
                        1.3333333333333333, 1.5, 1.6666666666666665, 1.8333333333333333, 2.0});
  // Every generated plant points at the line of its generate entry.
  ASSERT_EQ(sc.plant_line.size(), 10u);
  for (const auto& [name, line] : sc.plant_line) EXPECT_EQ(line, 18) << name;
}

TEST(ScenarioIo, PaperCleanHasTheConstantsOfTheModel) {
  const rl::ScenarioSpec s = LoadScenario(SourcePath("scenarios/paper-clean.yaml")).spec;
  EXPECT_EQ(s.name, "paper-clean");
  EXPECT_EQ(s.sample_period, 0.1);
  EXPECT_EQ(s.dynamics, rl::Dynamics::kLinear);
  EXPECT_EQ(s.p_max, 6.0);
  EXPECT_EQ(s.observation_state_variance, 0.0);
  EXPECT_EQ(s.observation_fading_variance, 0.0);
  EXPECT_FALSE(s.controller_uses_observation);
  EXPECT_EQ(s.discount, 0.95);
  EXPECT_EQ(s.train_episodes, 1000);
  EXPECT_EQ(s.train_horizon, 5);
  EXPECT_EQ(s.test_horizon, 30);
  ExpectPaperPlants(s, {0.5, 0.6071428571428571, 0.7142857142857143, 0.8214285714285714,
                        0.9285714285714286, 1.0357142857142856, 1.1428571428571428, 1.25,
                        1.3571428571428572, 1.4642857142857142, 1.5714285714285714,
                        1.6785714285714286, 1.7857142857142856, 1.8928571428571428, 2.0});
}

TEST(ScenarioIo, PendulumTwinsDifferInTheDynamicsOnly) {
  const rl::ScenarioSpec lin = LoadScenario(SourcePath("scenarios/pendulum-linearised.yaml")).spec;
  const rl::ScenarioSpec non = LoadScenario(SourcePath("scenarios/pendulum-nonlinear.yaml")).spec;
  EXPECT_EQ(lin.dynamics, rl::Dynamics::kLinearised);
  EXPECT_EQ(non.dynamics, rl::Dynamics::kNonlinear);
  ASSERT_EQ(lin.plants.size(), 4u);
  const double lengths[] = {0.8, 1.0666666666666667, 1.3333333333333335, 1.6};
  for (int i = 0; i < 4; ++i) {
    const rl::PlantSpec& p = lin.plants[i];
    EXPECT_EQ(p.name, "pend" + std::to_string(i + 1));
    const auto* pe = dynamic_cast<const plants::PendulumPlant*>(p.plant.get());
    ASSERT_NE(pe, nullptr);
    EXPECT_EQ(pe->params().g, 9.81);
    EXPECT_EQ(pe->params().length, lengths[i]);
    EXPECT_EQ(pe->params().mass, 1.0);
    EXPECT_EQ(pe->params().damping, 0.1);
    EXPECT_EQ(p.controller_Q, MatrixXd(Eigen::Vector2d(1.0, 0.1).asDiagonal()));
    EXPECT_EQ(p.controller_R, M1(0.1));
    EXPECT_EQ(p.process_noise, MatrixXd(Eigen::Vector2d(1e-4, 1e-3).asDiagonal()));
    EXPECT_EQ(p.initial_covariance, MatrixXd(Eigen::Vector2d(0.01, 0.01).asDiagonal()));
    EXPECT_EQ(p.cost_Q, MatrixXd(Eigen::Vector2d(1.0, 0.1).asDiagonal()));
  }
  EXPECT_EQ(lin.integrator.method, plants::IntegratorOptions::Method::kBdf);
  EXPECT_EQ(lin.integrator.rtol, 1e-8);
  EXPECT_EQ(lin.integrator.atol, 1e-10);
  EXPECT_EQ(lin.train_horizon, 20);
  EXPECT_EQ(lin.test_episodes, 500);
  EXPECT_EQ(lin.test_horizon, 60);
  rl::ScenarioSpec non_as_lin = non;
  non_as_lin.dynamics = rl::Dynamics::kLinearised;
  non_as_lin.name = lin.name;
  ExpectSpecEqual(non_as_lin, lin);
}

TEST(ScenarioIo, PendulumExpressionHasThePlantsOfPendulumNonlinear) {
  const rl::ScenarioSpec ex = LoadScenario(SourcePath("scenarios/pendulum-expression.yaml")).spec;
  const rl::ScenarioSpec non = LoadScenario(SourcePath("scenarios/pendulum-nonlinear.yaml")).spec;
  ASSERT_EQ(ex.plants.size(), non.plants.size());
  for (std::size_t i = 0; i < ex.plants.size(); ++i) {
    SCOPED_TRACE(ex.plants[i].name);
    const auto* e = dynamic_cast<const plants::ExpressionPlant*>(ex.plants[i].plant.get());
    const auto* p = dynamic_cast<const plants::PendulumPlant*>(non.plants[i].plant.get());
    ASSERT_NE(e, nullptr);
    ASSERT_NE(p, nullptr);
    // linspace in a generate entry gives each plant its own parameter, as for the built-in model.
    ASSERT_EQ(e->expressions().params.size(), 4u);
    EXPECT_EQ(e->expressions().params[1].first, "l");
    EXPECT_EQ(e->expressions().params[1].second, p->params().length);
    EXPECT_TRUE(e->has_jacobian());
    for (int k = 0; k < 10; ++k) {
      const Eigen::Vector2d x(std::sin(1.3 * k), 2 * std::cos(0.7 * k));
      const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, std::sin(0.4 * k));
      EXPECT_LT((e->Evaluate(x, u) - p->Evaluate(x, u)).norm(), 1e-13);
    }
  }
  // Everything but the model is the same.
  rl::ScenarioSpec as_non = ex;
  as_non.name = non.name;
  for (std::size_t i = 0; i < as_non.plants.size(); ++i) as_non.plants[i].plant = non.plants[i].plant;
  ExpectSpecEqual(as_non, non);
}

TEST(ScenarioIo, ExpressionPlantsRoundTripWithTheirJacobianAndOperatingPoint) {
  const std::string good = R"yaml(
sample_period: 0.1
power_budget: 1
dynamics: nonlinear
plants:
  - name: tank
    model: expression
    states: [h, v]
    inputs: ["on"]             # YAML 1.1 would read a bare on as a boolean
    params: {area: 0.5, k: 0.30000000000000004}
    f: [v, "(on - k*v)/area - (h > 2 ? 1 : 0)*h + 0.5*(1 - h)"]
    jacobian:
      dfdx: [[0, 1], ["-0.5 - (h > 2 ? 1 : 0)", -k/area]]
      dfdu: [[0], [1/area]]
    operating_point: {x: [1, 0], u: [0]}
)yaml";
  const rl::ScenarioSpec spec = ParseScenario(good, "x.yaml").spec;
  const std::string resolved = ResolvedScenarioYaml(spec);
  const rl::ScenarioSpec again = ParseScenario(resolved, "resolved.yaml").spec;
  ExpectSpecEqual(spec, again);
  EXPECT_EQ(ResolvedScenarioYaml(again), resolved);
  EXPECT_NE(resolved.find("inputs: [\"on\"]"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("\"(on - k*v)/area - (h > 2 ? 1 : 0)*h + 0.5*(1 - h)\""), std::string::npos) << resolved;
}

TEST(ScenarioIo, ExampleScenariosBuildASystem) {
  for (const std::string& f : kExampleScenarios) {
    SCOPED_TRACE(f);
    const LoadedScenario sc = LoadScenario(SourcePath(f));
    const rl::System sys = BuildSystem(sc);
    EXPECT_EQ(sys.m(), static_cast<int>(sc.spec.plants.size()));
  }
}

// ---------------------------------------------------------------------------------------------
// Defaults, shorthands, generate rules

const char* kMinimal = R"(
sample_period: 0.2
power_budget: 2
plants:
  - {name: a, model: scalar, alpha: 1.5}
)";

TEST(ScenarioIo, DefaultsAreTheSpecDefaults) {
  const rl::ScenarioSpec s = ParseScenario(kMinimal, "min.yaml").spec;
  const rl::ScenarioSpec d;
  const plants::IntegratorOptions io;
  EXPECT_EQ(s.name, d.name);
  EXPECT_EQ(s.sample_period, 0.2);
  EXPECT_EQ(s.p_max, 2.0);
  EXPECT_EQ(s.dynamics, d.dynamics);
  EXPECT_EQ(s.seed, d.seed);
  EXPECT_EQ(s.observation_state_variance, d.observation_state_variance);
  EXPECT_EQ(s.observation_fading_variance, d.observation_fading_variance);
  EXPECT_EQ(s.controller_uses_observation, d.controller_uses_observation);
  EXPECT_EQ(s.loss_action, d.loss_action);
  EXPECT_EQ(s.discount, d.discount);
  EXPECT_EQ(s.train_episodes, d.train_episodes);
  EXPECT_EQ(s.train_horizon, d.train_horizon);
  EXPECT_EQ(s.test_episodes, d.test_episodes);
  EXPECT_EQ(s.test_horizon, d.test_horizon);
  EXPECT_EQ(s.integrator.rtol, io.rtol);
  EXPECT_EQ(s.integrator.atol, io.atol);
  EXPECT_EQ(s.integrator.max_steps, io.max_steps);
  EXPECT_EQ(s.integrator.method, io.method);
  ASSERT_EQ(s.plants.size(), 1u);
  const rl::PlantSpec& p = s.plants[0];
  const auto* sp = dynamic_cast<const plants::ScalarPlant*>(p.plant.get());
  ASSERT_NE(sp, nullptr);
  EXPECT_EQ(sp->alpha(), 1.5);
  EXPECT_EQ(sp->beta(), 1.0);
  EXPECT_EQ(p.controller_Q, M1(1));
  EXPECT_EQ(p.controller_R, M1(1));
  EXPECT_FALSE(p.K);
  EXPECT_EQ(p.process_noise, M1(1));
  EXPECT_EQ(p.initial_covariance, M1(1));
  EXPECT_EQ(p.cost_Q, M1(1));
  EXPECT_EQ(p.fading_rate, 1.0);
}

TEST(ScenarioIo, BuiltInModelParametersDefaultToThePlantStructs) {
  const rl::ScenarioSpec s = ParseScenario(R"(
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - {name: pend, model: pendulum}
  - {name: cart, model: cartpole}
)", "x.yaml").spec;
  const plants::PendulumParams pp;
  const plants::CartPoleParams cp;
  const auto* pe = dynamic_cast<const plants::PendulumPlant*>(s.plants[0].plant.get());
  const auto* ca = dynamic_cast<const plants::CartPolePlant*>(s.plants[1].plant.get());
  ASSERT_NE(pe, nullptr);
  ASSERT_NE(ca, nullptr);
  EXPECT_EQ(pe->params().g, pp.g);
  EXPECT_EQ(pe->params().length, pp.length);
  EXPECT_EQ(pe->params().mass, pp.mass);
  EXPECT_EQ(pe->params().damping, pp.damping);
  EXPECT_EQ(ca->params().g, cp.g);
  EXPECT_EQ(ca->params().cart_mass, cp.cart_mass);
  EXPECT_EQ(ca->params().pole_mass, cp.pole_mass);
  EXPECT_EQ(ca->params().half_length, cp.half_length);
  EXPECT_EQ(s.plants[1].cost_Q, MatrixXd::Identity(4, 4));  // I of the plant's size
}

TEST(ScenarioIo, MatrixShorthands) {
  const rl::ScenarioSpec s = ParseScenario(R"(
sample_period: 0.1
power_budget: 1
plant_defaults:
  process_noise: 0.5                      # s I
plants:
  - name: a
    model: linear
    Ac: [[0, 1], [2, 0]]
    Bc: [[0], [1]]
    initial_state: [0.1, 0.2]             # diagonal
    cost: [[2, 0.5], [0.5, 1]]            # full, by rows
    controller: {Q: 3, R: [[0.25]]}
  - name: b
    model: linear
    Ac: [[0, 1], [2, 0]]
    Bc: [[0], [1]]
    process_noise: [[1, 0], [0, 0]]       # the plant's own value wins over plant_defaults
    controller: {K: [[10, 5]]}            # a given gain, q x n
)", "x.yaml").spec;
  const rl::PlantSpec& a = s.plants[0];
  EXPECT_EQ(a.process_noise, 0.5 * MatrixXd::Identity(2, 2));
  EXPECT_EQ(a.initial_covariance, MatrixXd(Eigen::Vector2d(0.1, 0.2).asDiagonal()));
  MatrixXd cost(2, 2);
  cost << 2, 0.5, 0.5, 1;
  EXPECT_EQ(a.cost_Q, cost);
  EXPECT_EQ(a.controller_Q, 3.0 * MatrixXd::Identity(2, 2));
  EXPECT_EQ(a.controller_R, M1(0.25));
  MatrixXd Ac(2, 2);
  Ac << 0, 1, 2, 0;
  EXPECT_EQ(dynamic_cast<const plants::LinearPlant&>(*a.plant).Ac(), Ac);
  const rl::PlantSpec& b = s.plants[1];
  MatrixXd W(2, 2);
  W << 1, 0, 0, 0;
  EXPECT_EQ(b.process_noise, W);
  ASSERT_TRUE(b.K.has_value());
  MatrixXd K(1, 2);
  K << 10, 5;
  EXPECT_EQ(*b.K, K);
  EXPECT_EQ(b.controller_Q, MatrixXd::Identity(2, 2));  // unused with a given K
}

TEST(ScenarioIo, ControllerWeightsAreFilledInOneByOne) {
  const rl::ScenarioSpec s = ParseScenario(R"(
sample_period: 0.1
power_budget: 1
plant_defaults:
  controller: {Q: 2, R: 0.5}
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 1, controller: {R: 0.1}}
  - {name: c, model: scalar, alpha: 1, controller: {K: 3}}
)", "x.yaml").spec;
  EXPECT_EQ(s.plants[0].controller_Q, M1(2));
  EXPECT_EQ(s.plants[0].controller_R, M1(0.5));
  EXPECT_EQ(s.plants[1].controller_Q, M1(2));    // from plant_defaults
  EXPECT_EQ(s.plants[1].controller_R, M1(0.1));  // the plant's own
  EXPECT_FALSE(s.plants[1].K);
  ASSERT_TRUE(s.plants[2].K);
  EXPECT_EQ(*s.plants[2].K, M1(3));
}

TEST(ScenarioIo, GenerateRules) {
  const LoadedScenario sc = ParseScenario(R"(
sample_period: 0.1
power_budget: 1
plants:
  - name: first
    model: scalar
    alpha: 0.1
  - generate:
      count: 5
      name: "g{i}"
      model: scalar
      alpha: {linspace: [1.0, 3.0]}
      beta: {logspace: [0.01, 100]}
      fading_rate: {list: [1, 2, 3, 4, 5]}
      cost: 2.5
      process_noise: {list: [1, [2], [[3]], 4, 5]}
      controller: {Q: {linspace: [1, 1]}, R: {logspace: [1, 2]}}
  - generate: {count: 1, name: solo, model: scalar, alpha: {linspace: [7, 9]}, beta: {logspace: [3, 4]}}
)", "x.yaml");
  const auto& p = sc.spec.plants;
  ASSERT_EQ(p.size(), 7u);
  auto alpha = [&](int i) { return dynamic_cast<const plants::ScalarPlant&>(*p[i].plant).alpha(); };
  auto beta = [&](int i) { return dynamic_cast<const plants::ScalarPlant&>(*p[i].plant).beta(); };
  const double lin[] = {1.0, 1.5, 2.0, 2.5, 3.0};
  const double geo[] = {0.01, 0.1, 1.0, 10.0, 100.0};
  for (int i = 0; i < 5; ++i) {
    const rl::PlantSpec& g = p[1 + i];
    SCOPED_TRACE(g.name);
    EXPECT_EQ(g.name, "g" + std::to_string(i + 1));
    EXPECT_EQ(alpha(1 + i), lin[i]);
    EXPECT_NEAR(beta(1 + i), geo[i], 1e-15 * geo[i]);
    EXPECT_EQ(g.fading_rate, i + 1.0);
    EXPECT_EQ(g.cost_Q, M1(2.5));
    EXPECT_EQ(g.process_noise, M1(i + 1.0));
    EXPECT_EQ(g.controller_Q, M1(1.0));
    EXPECT_NEAR(g.controller_R(0, 0), std::pow(2.0, i / 4.0), 1e-15);  // geomspace(1, 2, 5)
    EXPECT_EQ(sc.plant_line.at(g.name), 8);
  }
  EXPECT_EQ(beta(1), 0.01);  // the ends are exact
  EXPECT_EQ(beta(5), 100.0);
  EXPECT_EQ(p[0].name, "first");
  EXPECT_EQ(sc.plant_line.at("first"), 5);
  EXPECT_EQ(p[6].name, "solo");
  EXPECT_EQ(alpha(6), 7.0);  // numpy.linspace(7, 9, 1) == [7]
  EXPECT_EQ(beta(6), 3.0);
  EXPECT_EQ(sc.plant_line.at("solo"), 18);
}

TEST(ScenarioIo, LinspaceMatchesNumpyExactly) {
  // numpy.linspace(0, 1, 7): start + i * ((stop - start) / (n - 1)), the last value exactly stop.
  const rl::ScenarioSpec s = ParseScenario(R"(
sample_period: 0.1
power_budget: 1
plants:
  - generate: {count: 7, name: "p{i}", model: scalar, alpha: {linspace: [0, 1]}}
)", "x.yaml").spec;
  for (int i = 0; i < 7; ++i) {
    const double expected = i == 6 ? 1.0 : 0.0 + i * (1.0 / 6);
    EXPECT_EQ(dynamic_cast<const plants::ScalarPlant&>(*s.plants[i].plant).alpha(), expected) << i;
  }
}

TEST(ScenarioIo, GeneratedNamesFromAList) {
  const rl::ScenarioSpec s = ParseScenario(R"(
sample_period: 0.1
power_budget: 1
plants:
  - generate: {count: 3, name: {list: [left, middle, right]}, model: scalar, alpha: 1}
)", "x.yaml").spec;
  ASSERT_EQ(s.plants.size(), 3u);
  EXPECT_EQ(s.plants[0].name, "left");
  EXPECT_EQ(s.plants[2].name, "right");
}

// ---------------------------------------------------------------------------------------------
// Resolved YAML

TEST(ScenarioIo, ResolvedYamlRoundTripsTheExampleScenarios) {
  std::vector<std::string> files = kExampleScenarios;
  files.push_back(TestDataPath("good/mixed-models.yaml"));
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const std::string path = f[0] == '/' ? f : SourcePath(f);
    const rl::ScenarioSpec spec = LoadScenario(path).spec;
    const std::string text = ResolvedScenarioYaml(spec);
    const rl::ScenarioSpec again = ParseScenario(text, "resolved.yaml").spec;
    ExpectSpecEqual(spec, again);
    EXPECT_EQ(ResolvedScenarioYaml(again), text);  // a fixed point
    // Every plant is explicit: no generate entries, no defaults left to apply.
    EXPECT_EQ(text.find("generate"), std::string::npos);
    EXPECT_NE(text.find("integrator:"), std::string::npos);
  }
}

TEST(ScenarioIo, ResolvedYamlKeepsFullPrecision) {
  rl::ScenarioSpec spec = ParseScenario(kMinimal, "x.yaml").spec;
  spec.sample_period = 0.1 + 0.2;  // 0.30000000000000004
  spec.p_max = 1.0 / 3.0;
  spec.plants[0].plant = std::make_shared<plants::ScalarPlant>(std::nextafter(1.0, 2.0), 1e-300);
  spec.plants[0].cost_Q = M1(std::sqrt(2.0));
  spec.seed = 18446744073709551615ull;
  const std::string text = ResolvedScenarioYaml(spec);
  const rl::ScenarioSpec again = ParseScenario(text, "x.yaml").spec;
  ExpectSpecEqual(spec, again);
  // Exponents carry a decimal point, so that YAML 1.1 readers (PyYAML) see a number too.
  EXPECT_NE(text.find("beta: 1.0e-300"), std::string::npos) << text;
}

TEST(ScenarioIo, MixedModelsBuild) {
  const LoadedScenario sc = LoadScenario(TestDataPath("good/mixed-models.yaml"));
  const rl::System sys = BuildSystem(sc);
  EXPECT_EQ(sys.m(), 4);
  EXPECT_EQ(sys.state_dim(), 2 + 1 + 2 + 4);
}

// ---------------------------------------------------------------------------------------------
// docs/scenario-format.md: its examples load, and its error examples are real messages.

TEST(ScenarioIo, DocumentationExamplesLoad) {
  const std::string doc = ReadFile(SourcePath("docs/scenario-format.md"));
  const std::vector<std::string> blocks = YamlBlocks(doc);
  ASSERT_GE(blocks.size(), 5u);  // the five below, then later sections' examples
  // The complete example.
  const LoadedScenario full = ParseScenario(blocks[0], "example.yaml");
  EXPECT_EQ(full.spec.plants.size(), 12u);
  EXPECT_EQ(BuildSystem(full).m(), 12);
  // The generate example and the paper's plants.
  const rl::ScenarioSpec gen =
      ParseScenario("sample_period: 0.05\npower_budget: 1\ndynamics: nonlinear\n" + blocks[2], "gen.yaml").spec;
  ASSERT_EQ(gen.plants.size(), 4u);
  MatrixXd cost3(2, 2);
  cost3 << 1, 0, 0, 0.1;
  EXPECT_EQ(gen.plants[0].cost_Q, MatrixXd::Identity(2, 2));
  EXPECT_EQ(gen.plants[1].cost_Q, 2 * MatrixXd::Identity(2, 2));
  EXPECT_EQ(gen.plants[2].cost_Q, cost3);
  const rl::ScenarioSpec paper =
      ParseScenario("sample_period: 0.1\npower_budget: 3\nplants:\n" + blocks[3], "paper.yaml").spec;
  const rl::ScenarioSpec noisy = LoadScenario(SourcePath("scenarios/paper-noisy.yaml")).spec;
  ASSERT_EQ(paper.plants.size(), noisy.plants.size());
  for (std::size_t i = 0; i < paper.plants.size(); ++i) {
    EXPECT_EQ(paper.plants[i].name, noisy.plants[i].name);
    ExpectPlantModelEqual(*paper.plants[i].plant, *noisy.plants[i].plant, paper.plants[i].name);
  }
  // The resolved scenario shown is the start of the real one.
  const std::string resolved =
      ResolvedScenarioYaml(LoadScenario(SourcePath("scenarios/paper-noisy.yaml")).spec);
  EXPECT_EQ(resolved.rfind(blocks[4], 0), 0u) << resolved.substr(0, blocks[4].size());
}

TEST(ScenarioIo, AnchorsAndAliasesWork) {
  const rl::ScenarioSpec s = ParseScenario(R"(
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1, cost: &c [[2]]}
  - {name: b, model: scalar, alpha: 1, cost: *c}
)", "x.yaml").spec;
  EXPECT_EQ(s.plants[1].cost_Q, M1(2));
}

}  // namespace
}  // namespace wcs::formats

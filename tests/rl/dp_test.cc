// The dynamic-programming reference (rl/dp.cc): against a closed form for one plant, against a
// Monte Carlo run of its own policy through the simulator for two, under refinement, and the
// scenarios it must refuse.

#include "wcs/rl/dp.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/simulate.h"
#include "wcs/rl/statistics.h"

namespace wcs::testing {
namespace {

rl::System LoadSystem(const std::string& file, const std::vector<std::string>& overrides = {}) {
  return formats::BuildSystem(formats::LoadScenario(SourcePath("scenarios/" + file), overrides));
}

// One plant dx/dt = alpha x + u sampled at Ts, discrete LQR (Qc, Rc) by Riccati iteration, with
// Bernoulli(qbar) packets, qbar = E[1 - exp(-h p)] = p / (lambda + p) for h ~ Exp(lambda):
// sigma2_{t+1} = (qbar (A - B K)^2 + (1 - qbar) A^2) sigma2_t + W, J = Q sum_{t=1}^T sigma2_t.
double ClosedFormOnePlantCost(double alpha, double Ts, double Qc, double Rc, double W, double S0, double Q,
                              double lambda, double p, int T) {
  const double A = std::exp(alpha * Ts), B = (std::exp(alpha * Ts) - 1.0) / alpha;
  double P = Qc;
  for (int k = 0; k < 10000; ++k) P = A * A * P - (A * P * B) * (A * P * B) / (Rc + B * P * B) + Qc;
  const double K = B * P * A / (Rc + B * P * B);
  const double qbar = p / (lambda + p), a = qbar * (A - B * K) * (A - B * K) + (1 - qbar) * A * A;
  double s = S0, J = 0.0;
  for (int t = 1; t <= T; ++t) {
    s = a * s + W;
    J += Q * s;
  }
  return J;
}

TEST(Dp, OnePlantValueMatchesTheClosedFormSecondMomentRecursionWithinItsBound) {
  const rl::System system = LoadSystem("dp1.yaml");
  rl::DpOptions o;  // the defaults of wcs dp
  o.threads = 2;
  const rl::DpErrorStudy st = rl::SolveDpWithErrorBound(system, 40, o);
  const double exact = ClosedFormOnePlantCost(2.0, 0.1, 1.0, 0.1, 1.0, 1.0, 1.0, 1.0, 0.6, 40);
  EXPECT_NEAR(st.base.value, exact, st.bound) << "bound " << st.bound;
  EXPECT_LT(st.bound, 3e-3 * exact);
  EXPECT_EQ(st.base.monotonicity_violations, 0);
}

TEST(Dp, OnePlantValueMatchesTheClosedFormForAShortHorizonAndAStablePlant) {
  const rl::System system =
      LoadSystem("dp1.yaml", {"plants[0].generate.alpha=-0.5", "power_budget=2.5", "plant_defaults.initial_state=3"});
  rl::DpOptions o;
  o.nodes = 40;
  const double J = rl::SolveDp(system, 3, o).value;
  EXPECT_NEAR(J, ClosedFormOnePlantCost(-0.5, 0.1, 1.0, 0.1, 1.0, 3.0, 1.0, 1.0, 2.5, 3), 5e-4);
}

TEST(Dp, BestSplitIsTheMinimumOfABruteForceScan) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int K = 17;
  std::vector<double> q1(K), q2(K);
  for (int trial = 0; trial < 200; ++trial) {
    const double C00 = 10 + 10 * U(rng), C10 = C00 - 5 * U(rng), C01 = C00 - 5 * U(rng);
    const double C11 = std::min(C10, C01) - 2 * U(rng) + 0.5 * U(rng);
    const double C[4] = {C00, C10, C01, C11};
    const double h1 = -std::log(U(rng)), h2 = -std::log(U(rng)), P = 0.2 + 2 * U(rng);
    policy::DpActionGrid(h1, h2, P, K, q1.data(), q2.data());
    double p1 = -1;
    const double f = policy::DpBestSplit(C, h1, h2, P, K, q1.data(), q2.data(), &p1);
    double best = 1e300;
    for (int k = 0; k <= 100000; ++k) {
      const double p = P * k / 100000, a = 1 - std::exp(-h1 * p), b = 1 - std::exp(-h2 * (P - p));
      best = std::min(best, a * (C10 - C00) + b * (C01 - C00) + a * b * (C11 - C10 - C01 + C00));
    }
    ASSERT_GE(p1, 0.0);
    ASSERT_LE(p1, P);
    EXPECT_GE(f, best - 1e-9 * std::abs(C00));
    EXPECT_LE(f - best, 1e-3 * std::abs(best) + 1e-9) << "trial " << trial;
  }
}

TEST(Dp, TwoPlantValueAgreesWithAMonteCarloRunOfItsPolicyThroughTheSimulator) {
  const rl::System system = LoadSystem("dp2.yaml");
  const int T = 12;
  rl::DpOptions o;
  o.nodes = 32;
  o.fading_points = 8;
  o.threads = 2;
  rl::DpSolution sol = rl::SolveDp(system, T, o);
  auto table = std::make_shared<const policy::DpTable>(sol.table);
  const policy::DpPolicy dp(system.layout(), table, "test");
  rl::SimulationOptions so;
  so.episodes = 40000;
  so.horizon = T;
  so.seed = 11;
  so.threads = 2;
  const rl::SimulationResult r = rl::Simulate(system, dp, so);
  const rl::CostSummary s = rl::Summarise(r.cost, r.diverged);
  EXPECT_NEAR(s.mean, sol.value, 4 * s.std_error) << "MC " << s.mean << " +- " << s.std_error;
}

TEST(Dp, RefiningEveryPartOfTheMethodChangesTheValueByLessThanTheStatedBound) {
  const rl::System system = LoadSystem("dp2.yaml");
  const int T = 10;
  rl::DpOptions o;
  o.nodes = 20;
  o.box = 300;
  o.fading_points = 5;
  o.noise_points = 8;
  o.action_points = 9;
  o.threads = 2;
  const rl::DpErrorStudy st = rl::SolveDpWithErrorBound(system, T, o);
  rl::DpOptions fine;
  fine.nodes = 41;
  fine.box = 3000;
  fine.fading_points = 12;
  fine.noise_points = 16;
  fine.action_points = 17;
  fine.threads = 2;
  const double J_fine = rl::SolveDp(system, T, fine).value;
  EXPECT_GT(st.bound, 0.0);
  EXPECT_LT(std::abs(J_fine - st.base.value), st.bound)
      << "coarse " << st.base.value << " fine " << J_fine << " bound " << st.bound;
  EXPECT_EQ(st.refinements.size(), 5u);
  EXPECT_EQ(st.base.monotonicity_violations, 0);
}

TEST(Dp, TheValueDoesNotDependOnTheThreadCount) {
  const rl::System system = LoadSystem("dp2.yaml");
  rl::DpOptions o;
  o.nodes = 12;
  o.fading_points = 3;
  const rl::DpSolution a = rl::SolveDp(system, 5, o);
  o.threads = 2;
  const rl::DpSolution b = rl::SolveDp(system, 5, o);
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.table.next_value, b.table.next_value);
}

TEST(Dp, ConstantAllocationCostIsTheClosedFormAndAgreesWithTheFixedPolicysMonteCarlo) {
  const rl::System one = LoadSystem("dp1.yaml");
  EXPECT_NEAR(rl::ConstantAllocationCost(rl::DpPlants(one, "dp1"), {0.6}, 40),
              ClosedFormOnePlantCost(2.0, 0.1, 1.0, 0.1, 1.0, 1.0, 1.0, 1.0, 0.6, 40), 1e-6);
  const rl::System two = LoadSystem("dp2.yaml");
  const double J = rl::ConstantAllocationCost(rl::DpPlants(two, "dp2"), {0.1, 0.5}, 10);
  EXPECT_NEAR(J, ClosedFormOnePlantCost(0.5, 0.1, 1.0, 0.1, 1.0, 1.0, 1.0, 1.0, 0.1, 10) +
                     ClosedFormOnePlantCost(2.0, 0.1, 1.0, 0.1, 1.0, 1.0, 1.0, 1.0, 0.5, 10), 1e-9);
  const auto fixed = rl::MakePolicy("fixed:0.1/0.5", two);
  rl::SimulationOptions so;
  so.episodes = 40000;
  so.horizon = 10;
  so.threads = 2;
  const rl::SimulationResult r = rl::Simulate(two, *fixed, so);
  const rl::CostSummary s = rl::Summarise(r.cost, r.diverged);
  EXPECT_NEAR(s.mean, J, 4 * s.std_error);
  for (const char* bad : {"fixed:0.1", "fixed:0.1/0.6", "fixed:-0.1/0.5", "fixed:a/0.5", "fixed:0.1//0.5"})
    EXPECT_THROW(rl::MakePolicy(bad, two), InputError) << bad;
}

TEST(Dp, RefusesWhatItDoesNotModelNamingTheKey) {
  auto message = [](const rl::System& s) {
    try {
      rl::DpPlants(s, "S.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(LoadSystem("paper-noisy.yaml")).find("S.yaml: plants: expected 1 or 2 plants"), std::string::npos);
  EXPECT_NE(message(LoadSystem("dp2.yaml", {"observation.state_variance=0.4"})).find("observation.state_variance"),
            std::string::npos);
  EXPECT_NE(message(LoadSystem("dp2.yaml", {"observation.fading_variance=0.1"})).find("observation.fading_variance"),
            std::string::npos);
  EXPECT_NE(message(LoadSystem("dp2.yaml", {"observation.fading_delay=1"})).find("S.yaml: observation.fading_delay: expected 0"),
            std::string::npos);
  EXPECT_NE(message(LoadSystem("dp2.yaml", {"loss_action=hold"})).find("loss_action: expected operating-point"),
            std::string::npos);
  EXPECT_EQ(message(LoadSystem("dp2.yaml")), "no error");
}

// Gauss-Markov fading of one plant (GaussMarkovCost): at rho = 0 the closed form of i.i.d.
// fading; its error bound is small; and at rho = 0.9 a Monte Carlo of the simulator (the whole
// budget to the one plant, `equal`) agrees within 4 standard errors plus the bound, while the
// i.i.d. closed form is many standard errors away (so the check sees the correlation).
TEST(DpGaussMarkov, EqualsTheClosedFormAtRhoZeroAndTheSimulatorAtRhoPointNine) {
  const std::vector<std::string> gm = {"channel.fading.model=gauss-markov", "channel.fading.correlation=0.9",
                                       "plants[0].generate.alpha=1.0", "power_budget=1.5"};
  const rl::System sys = LoadSystem("dp1.yaml", gm);
  const std::vector<policy::DpPlant> plants = rl::DpPlants(sys, "dp1.yaml");
  ASSERT_EQ(plants.size(), 1u);
  bool is_gm = false;
  EXPECT_EQ(rl::DpFadingCorrelation(sys, &is_gm), 0.9);
  EXPECT_TRUE(is_gm);
  const double P = sys.spec().p_max;
  constexpr int kT = 40;
  const rl::GaussMarkovOptions o;
  const double iid = rl::ConstantAllocationCost(plants, {P}, kT);
  // At rho = 0 the error bound must cover the actual error, and be small.
  const rl::GaussMarkovStudy at0 = rl::GaussMarkovCostWithErrorBound(plants[0], 0.0, P, kT, o);
  EXPECT_NEAR(at0.value, iid, at0.bound);
  EXPECT_LT(at0.bound, 1e-4 * iid);
  const rl::GaussMarkovStudy st = rl::GaussMarkovCostWithErrorBound(plants[0], 0.9, P, kT, o);
  ASSERT_EQ(st.refinements.size(), 3u);
  EXPECT_LT(st.bound, 1e-4 * st.value);

  rl::SimulationOptions so;
  so.episodes = 200000;
  so.horizon = kT;
  so.seed = 5;
  so.threads = 2;
  const auto equal = rl::MakePolicy("equal", sys);
  const rl::SimulationResult r = rl::Simulate(sys, *equal, so);
  const rl::CostSummary s = rl::Summarise(r.cost, r.diverged);
  EXPECT_NEAR(s.mean, st.value, 4 * s.std_error + st.bound);
  EXPECT_GT(std::abs(s.mean - iid), 8 * s.std_error);
  std::printf("[ measure  ] rho 0: J = %.6f +- %.2g, closed form %.6f; rho 0.9: J = %.4f +- %.2g (%.2f s with the "
              "bound), Monte Carlo %.4f (SE %.4f)\n",
              at0.value, at0.bound, iid, st.value, st.bound, st.seconds, s.mean, s.std_error);
}

TEST(DpGaussMarkov, IsForOnePlantAndNotForTheGridProgram) {
  const rl::System two = LoadSystem("dp2.yaml", {"channel.fading.model=gauss-markov", "channel.fading.correlation=0.5"});
  try {
    rl::DpPlants(two, "dp2.yaml");
    ADD_FAILURE() << "two plants with Gauss-Markov fading were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dp2.yaml: channel.fading.model: expected iid-exponential with two plants"),
              std::string::npos)
        << e.what();
  }
  const rl::System one = LoadSystem("dp1.yaml", {"channel.fading.model=gauss-markov", "channel.fading.correlation=0.5"});
  EXPECT_NO_THROW(rl::DpPlants(one, "dp1.yaml"));
  EXPECT_THROW(rl::SolveDp(one, 10, rl::DpOptions{}, "dp1.yaml"), InputError);
  const rl::System shadowed = LoadSystem("dp1.yaml", {"channel.fading.model=gauss-markov", "channel.fading.correlation=0.5", "channel.fading.shadowing_db=3"});
  EXPECT_THROW(rl::DpPlants(shadowed, "dp1.yaml"), InputError);
}

TEST(Dp, QuadratureRulesIntegrateWhatTheyShould) {
  std::vector<double> z, w;
  rl::GaussHermiteNormal(6, &z, &w);
  double m2 = 0, m4 = 0, m10 = 0;
  for (int k = 0; k < 6; ++k) {
    m2 += w[k] * z[k] * z[k];
    m4 += w[k] * std::pow(z[k], 4);
    m10 += w[k] * std::pow(z[k], 10);
  }
  EXPECT_NEAR(m2, 1.0, 1e-13);
  EXPECT_NEAR(m4, 3.0, 1e-12);
  EXPECT_NEAR(m10, 945.0, 1e-9);
  std::vector<double> h, hw;
  rl::FadingRule(12, 2.0, &h, &hw);
  double total = 0, q = 0;
  for (std::size_t j = 0; j < h.size(); ++j) {
    total += hw[j];
    q += hw[j] * (1 - std::exp(-0.6 * h[j]));
  }
  EXPECT_NEAR(total, 1.0, 1e-14);
  EXPECT_NEAR(q, 0.6 / (2.0 + 0.6), 1e-6);  // E[1 - exp(-h p)] = p / (lambda + p)
  for (std::size_t j = 0; j < h.size(); ++j) EXPECT_GT(h[j], 0.0);
}

}  // namespace
}  // namespace wcs::testing

// learner.policy.plant_growth (docs/training.md, "Deep-set policies and transfer across m"): each
// plant's features end with its open-loop growth, log of the spectral radius of its discretised
// A. The growth is checked against closed forms (alpha Ts for a scalar plant; for the pendulum
// linearised upright, Ts times the larger root of s^2 + c s - g / l); the policy's feature column
// holds it; a deep-set policy with it runs, and keeps its parameters, on a scenario with ten times
// the plants; the central architecture refuses it; and a policy file keeps it.

#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "small_training.h"

namespace wcs::rl {
namespace {

policy::LearnedPolicyConfig GrowthConfig(policy::Architecture a) {
  policy::LearnedPolicyConfig c;
  c.architecture = a;
  c.hidden = {8, 8};
  c.plant_growth = true;
  return c;
}

TEST(PlantGrowth, ScalarPlantsGetAlphaTimesTheSamplePeriod) {
  for (int m : {10, 37}) {
    const ScenarioSpec spec = PaperScenario(PaperExperiment::kNoisy, m);
    const System sys(spec);
    ASSERT_EQ(sys.layout().m(), m);
    for (int i = 0; i < m; ++i) {
      // The paper's alphas, linspace(0.5, 2.0, m); A = exp(alpha Ts).
      const double alpha = 0.5 + 1.5 * i / (m - 1);
      EXPECT_NEAR(sys.layout().plants[i].growth, alpha * spec.sample_period, 1e-12) << "m " << m << ", plant " << i;
    }
  }
}

TEST(PlantGrowth, LinearisedPendulumGetsTheLargerRootOfItsCharacteristicPolynomial) {
  const formats::LoadedScenario sc = formats::LoadScenario(std::string(WCS_SOURCE_DIR) + "/scenarios/pendulum-linearised.yaml");
  const System sys(sc.spec);
  const double g = 9.81, mass = 1.0, b = 0.1, Ts = 0.05;
  ASSERT_EQ(sys.layout().m(), 4);
  for (int i = 0; i < 4; ++i) {
    const double l = 0.8 + 0.8 * i / 3.0;  // length: linspace(0.8, 1.6)
    // Upright: theta'' = (g / l) theta - c theta' + ..., c = b / (m l^2): eigenvalues the roots of
    // s^2 + c s - g / l; the discretised A has exp(s Ts), its spectral radius exp(s_max Ts).
    const double c = b / (mass * l * l);
    const double s_max = 0.5 * (-c + std::sqrt(c * c + 4.0 * g / l));
    EXPECT_NEAR(sys.layout().plants[i].growth, s_max * Ts, 1e-9) << "pendulum " << i;
  }
}

TEST(PlantGrowth, FeatureColumnHoldsTheGrowthAfterTheLogScale) {
  const System sys(PaperScenario(PaperExperiment::kNoisy, 4));
  for (auto a : {policy::Architecture::kPerPlant, policy::Architecture::kDeepSet}) {
    policy::LearnedPolicy with(sys.layout(), GrowthConfig(a));
    policy::LearnedPolicyConfig plain_cfg = GrowthConfig(a);
    plain_cfg.plant_growth = false;
    policy::LearnedPolicy plain(sys.layout(), plain_cfg);
    with.Initialize(1);
    plain.Initialize(1);
    // Per plant: |x_i| / s, log s, growth, h_i.
    ASSERT_EQ(with.feature_dim(), 4);
    ASSERT_EQ(plain.feature_dim(), 3);
    Matrix X(4, 3), H(4, 3);
    X << 1.0, -2.0, 0.5, 0.3, 4.0, -1.0, 2.0, 0.0, 1.0, 1.5, -0.5, 2.0;
    H << 0.5, 1.0, 2.0, 0.1, 0.2, 0.3, 1.0, 1.0, 1.0, 3.0, 0.4, 0.9;
    policy::LearnedPolicyWorkspace ww, wp;
    with.Logits(X, H, &ww);
    plain.Logits(X, H, &wp);
    const Matrix& fw = ww.features;
    const Matrix& fp = wp.features;
    ASSERT_EQ(fw.cols(), 12);
    for (Eigen::Index col = 0; col < fw.cols(); ++col) {
      const int i = static_cast<int>(col % 4);
      EXPECT_EQ(fw(0, col), fp(0, col));
      EXPECT_EQ(fw(1, col), fp(1, col));
      EXPECT_EQ(fw(2, col), sys.layout().plants[i].growth);
      EXPECT_EQ(fw(3, col), fp(2, col));
    }
  }
}

TEST(PlantGrowth, CentralArchitectureRefusesIt) {
  const System sys(PaperScenario(PaperExperiment::kNoisy, 4));
  try {
    policy::LearnedPolicy p(sys.layout(), GrowthConfig(policy::Architecture::kCentral));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("policy.plant_growth: expected false with the central architecture"),
              std::string::npos)
        << e.what();
  }
}

// The deep-set network with the growth learns on four very different plants: a paired gain over
// 5 standard errors against the near-equal split it starts from.
TEST(PlantGrowth, DeepSetPolicyWithItLearns) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), GrowthConfig(policy::Architecture::kDeepSet));
  pol.Initialize(2);
  TrainOptions o = ShortTraining(2);
  const PairedGain g = TrainAndMeasureGain(sys, pol, o, "deep-set with plant growth");
  EXPECT_GT(g.mean, 5.0 * g.se);
}

// A deep-set policy with the growth, trained briefly at m = 4 and written to a policy file, loads
// on the same experiment with 40 plants: same parameters, the new plants' growth in its
// features, a valid allocation that tells plants apart by their growth alone.
TEST(PlantGrowth, DeepSetPolicyFileKeepsItAndRunsOnTenTimesThePlants) {
  const ScenarioSpec small = PaperScenario(PaperExperiment::kNoisy, 4);
  const System sys(small);
  policy::LearnedPolicy pol(sys.layout(), GrowthConfig(policy::Architecture::kDeepSet));
  pol.Initialize(5);
  TrainOptions o = ShortTraining(2);
  o.iterations = 5;
  Trainer(sys, pol, o).Run();
  formats::PolicyFileInfo info;
  info.scenario_name = small.name;
  info.scenario_hash = formats::ScenarioHash(small);
  info.seed = 5;
  info.iterations = o.iterations;
  const std::string text = formats::PolicyJson(pol, info);
  EXPECT_NE(text.find("\"plant_growth\": true"), std::string::npos);
  const std::string path = ::testing::TempDir() + "/plant_growth_policy.json";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(text.c_str(), f);
    std::fclose(f);
  }
  const System big(PaperScenario(PaperExperiment::kNoisy, 40));
  EXPECT_THROW(formats::LoadPolicy(path, big, /*allow_other_scenario=*/false), InputError);
  const auto loaded = formats::LoadPolicy(path, big, /*allow_other_scenario=*/true);
  EXPECT_TRUE(loaded->config().plant_growth);
  EXPECT_EQ(loaded->params(), pol.params());
  const Matrix X = Matrix::Ones(40, 2), H = Matrix::Ones(40, 2);
  policy::LearnedPolicyWorkspace ws;
  loaded->Logits(X, H, &ws);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(ws.features(2, i), big.layout().plants[i].growth);
  Matrix P(40, 2);
  loaded->Allocate(X, H, P);
  EXPECT_GE(P.minCoeff(), 0.0);
  EXPECT_NEAR(P.col(0).sum(), big.layout().p_max, 1e-9 * big.layout().p_max);
  // Equal states and fading: only the growth tells the first plant from the last.
  EXPECT_NE(P(0, 0), P(39, 0));
  std::remove(path.c_str());
}

}  // namespace
}  // namespace wcs::rl

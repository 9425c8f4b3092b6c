// What lets a deep-set policy trained at one number of plants run at another
// (docs/training.md, "Deep-set policies and transfer across m"):
// - learner.policy.plant_growth: each plant's features end with its open-loop growth, log of the
//   spectral radius of its discretised A. The growth is checked against closed forms (alpha Ts
//   for a scalar plant; for the pendulum linearised upright, Ts times the larger root of
//   s^2 + c s - g / l); the policy's feature column holds it; a deep-set policy with it learns,
//   and runs with its parameters on a scenario with ten times the plants; the central
//   architecture refuses it; a policy file keeps it.
// - the state features' clip at sqrt(trained plants): |x_i| / s <= sqrt(m) for the RMS state s,
//   so at the training size the clip never acts, and on more plants an outlier's feature stays
//   in the range the network was trained on.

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

// One plant far from the others: at m plants its feature |x_i| / s tends to sqrt(m). A deep-set
// policy trained with 4 plants and run with 40 clips it to sqrt(4) = 2; at 4 plants nothing is
// clipped (the bound holds by itself), so its features there are those of an unbounded policy.
TEST(DeepSetTransfer, StateFeaturesOfMorePlantsAreClippedToTheTrainingSizesRange) {
  policy::LearnedPolicyConfig c;
  c.architecture = policy::Architecture::kDeepSet;
  c.hidden = {8};
  for (int m : {4, 40}) {
    const System sys(PaperScenario(PaperExperiment::kNoisy, m));
    policy::LearnedPolicy plain(sys.layout(), c), bounded(sys.layout(), c);
    plain.Initialize(1);
    bounded.Initialize(1);
    bounded.set_trained_plants(4);
    EXPECT_EQ(bounded.trained_plants(), 4);
    Matrix X = Matrix::Constant(m, 2, 1e-3), H = Matrix::Ones(m, 2);
    X(0, 0) = 1e3;   // plant 0 of episode 0 dominates: |x_0| / s -> sqrt(m)
    X(1, 1) = -0.5;  // episode 1: a moderate spread, below the bound at either size
    policy::LearnedPolicyWorkspace wp, wb;
    plain.Logits(X, H, &wp);
    bounded.Logits(X, H, &wb);
    const double rms = X.col(0).norm() / std::sqrt(static_cast<double>(m));
    EXPECT_NEAR(wp.features(0, 0), 1e3 / rms, 1e-12 * std::sqrt(static_cast<double>(m)));
    if (m == 4) {
      EXPECT_EQ(wb.features, wp.features);
      EXPECT_EQ(wb.logits, wp.logits);
    } else {
      EXPECT_GT(wp.features(0, 0), 6.0);         // near sqrt(40) = 6.32 unbounded
      EXPECT_EQ(wb.features(0, 0), 2.0);         // clipped to sqrt(4)
      EXPECT_EQ(wb.features.row(1), wp.features.row(1));  // log s untouched
      for (Eigen::Index col = 1; col < wb.features.cols(); ++col)
        if (wp.features(0, col) <= 2.0) {
          EXPECT_EQ(wb.features(0, col), wp.features(0, col)) << col;
        }
    }
  }
}

// The policy file records the training size when the policy runs at another (written by a
// policy loaded on more plants), and a policy loaded on more plants than it was trained with
// gets it from the file's plant count.
TEST(DeepSetTransfer, PolicyFileKeepsTheTrainingSize) {
  const ScenarioSpec small = PaperScenario(PaperExperiment::kNoisy, 4);
  const System sys(small), big(PaperScenario(PaperExperiment::kNoisy, 40));
  policy::LearnedPolicyConfig c;
  c.architecture = policy::Architecture::kDeepSet;
  c.hidden = {8};
  policy::LearnedPolicy pol(sys.layout(), c);
  pol.Initialize(3);
  formats::PolicyFileInfo info;
  info.scenario_name = small.name;
  info.scenario_hash = formats::ScenarioHash(small);
  const std::string text = formats::PolicyJson(pol, info);
  EXPECT_EQ(text.find("trained_plants"), std::string::npos);  // as in earlier files
  const std::string path = ::testing::TempDir() + "/deep_set_trained_plants.json";
  auto write = [&](const std::string& t) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(t.c_str(), f);
    std::fclose(f);
  };
  write(text);
  EXPECT_EQ(formats::LoadPolicy(path, sys, false)->trained_plants(), 4);
  const auto at40 = formats::LoadPolicy(path, big, true);
  EXPECT_EQ(at40->m(), 40);
  EXPECT_EQ(at40->trained_plants(), 4);
  const std::string again = formats::PolicyJson(*at40, info);
  EXPECT_NE(again.find("\"trained_plants\": 4"), std::string::npos);
  write(again);
  EXPECT_EQ(formats::LoadPolicy(path, big, true)->trained_plants(), 4);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace wcs::rl

// learner.baseline = paired (rl::Baseline::kPaired): episodes run in pairs on common random
// numbers and each member's baseline is its partner's return. The environment's copies are the
// episode they copy, draw for draw; the estimator has the expectation of plain REINFORCE's
// (statistically, against the batch-mean baseline's, unnormalised) with a smaller variance on
// the same work; the run is the same for any thread count, also with an odd batch, it learns,
// and the learners with a critic refuse it (library and command line, exit 2).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "wcs/common/check.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/reinforce.h"
#include "small_training.h"
#include "tests/support/test_support.h"

namespace wcs::rl {
namespace {

using testing::CommandResult;
using testing::RunWcs;
using testing::SourcePath;
using testing::TempDir;

policy::LearnedPolicyConfig SmallNet() {
  policy::LearnedPolicyConfig c;
  c.hidden = {32, 32};
  return c;
}

// Columns 2j and 2j + 1 of a repeat-2 batch are episode first + j of a plain batch: the same
// initial state (with its scale), fading, observations (paper-noisy: noisy states and fading),
// and, under the same allocation, the same packets, process noise and states at every step.
TEST(PairedRollouts, EnvironmentCopiesAreTheEpisodeTheyCopyDrawForDraw) {
  const System sys(PaperScenario(PaperExperiment::kNoisy, 5));
  const int m = sys.m(), pairs = 3;
  const std::uint64_t seed = 11, first = 40;
  Environment ref(sys, pairs), rep(sys, 2 * pairs);
  Vector s_ref(pairs), s_rep(2 * pairs);
  for (int j = 0; j < pairs; ++j) s_ref[j] = s_rep[2 * j] = s_rep[2 * j + 1] = 0.5 + j;
  ref.Reset(seed, first, pairs, &s_ref);
  rep.Reset(seed, first, 2 * pairs, &s_rep, 2);
  Matrix p_ref(m, pairs), p_rep(m, 2 * pairs);
  for (int t = 0; t < 6; ++t) {
    ref.Observe();
    rep.Observe();
    for (int j = 0; j < pairs; ++j)
      for (int c : {2 * j, 2 * j + 1}) {
        EXPECT_EQ(rep.x().col(c), ref.x().col(j)) << "t " << t << " column " << c;
        EXPECT_EQ(rep.x_obs().col(c), ref.x_obs().col(j)) << "t " << t << " column " << c;
        EXPECT_EQ(rep.h().col(c), ref.h().col(j)) << "t " << t << " column " << c;
        EXPECT_EQ(rep.h_obs().col(c), ref.h_obs().col(j)) << "t " << t << " column " << c;
      }
    // Some allocation that depends on the step and the plant, the same within a pair.
    for (int j = 0; j < pairs; ++j)
      for (int i = 0; i < m; ++i) p_ref(i, j) = sys.spec().p_max * (1.0 + ((i + t + j) % 3)) / (2.0 * m);
    for (int c = 0; c < 2 * pairs; ++c) p_rep.col(c) = p_ref.col(c / 2);
    ref.Step(p_ref);
    rep.Step(p_rep);
    for (int c = 0; c < 2 * pairs; ++c) {
      EXPECT_EQ(rep.success().col(c), ref.success().col(c / 2)) << "t " << t << " column " << c;
      EXPECT_EQ(rep.stage_cost()[c], ref.stage_cost()[c / 2]) << "t " << t << " column " << c;
    }
  }
  // Two different pairs are different episodes.
  EXPECT_NE(rep.x().col(0), rep.x().col(2));
}

// Mean gradient estimates at fixed parameters over many independent iterations (the episodes of
// iteration k are their own streams), with the plain cost signal and no normalisation, so that
// both estimators estimate the same gradient: the batch-mean baseline's, scaled by N / (N - 1)
// (its mean includes the episode itself), and the paired one's agree coordinate by coordinate
// within their standard errors (a z statistic per coordinate; the largest of the policy's
// coordinates stays below a bound a few-in-a-thousand chance would exceed), and on the
// projection on their common mean direction. The paired estimator's variance on that
// projection is the smaller.
TEST(PairedRollouts, EstimatesTheSameGradientAsTheBatchBaselineWithLessVariance) {
  ScenarioSpec spec = FourPlantScenario();
  spec.train_episodes = 60;
  spec.train_horizon = 10;
  const System sys(spec);
  policy::LearnedPolicy pol(sys.layout(), SmallNet());
  pol.Initialize(4);
  TrainOptions o = ShortTraining(2);
  o.returns = ReturnKind::kCost;
  o.normalise_advantages = false;
  o.std_initial = o.std_final = 0.5;
  TrainOptions op = o;
  op.baseline = Baseline::kPaired;
  Trainer batch(sys, pol, o), paired(sys, pol, op);
  batch.Prepare();
  paired.Prepare();
  const int K = 400;
  const Eigen::Index P = pol.num_params();
  Matrix gb(P, K), gp(P, K);
  Eigen::VectorXd g;
  const double N = spec.train_episodes;
  for (int k = 0; k < K; ++k) {
    batch.Iterate(k, &g);
    gb.col(k) = g * (N / (N - 1));
    paired.Iterate(K + k, &g);  // other episodes than the batch estimator's
    gp.col(k) = g;
  }
  const Eigen::VectorXd mb = gb.rowwise().mean(), mp = gp.rowwise().mean();
  auto var = [&](const Matrix& G, const Eigen::VectorXd& mean) {
    return Eigen::VectorXd(((G.colwise() - mean).array().square().rowwise().sum() / (K - 1)).matrix());
  };
  const Eigen::VectorXd vb = var(gb, mb), vp = var(gp, mp);
  double zmax = 0.0;
  int compared = 0;
  for (Eigen::Index i = 0; i < P; ++i) {
    const double se = std::sqrt((vb[i] + vp[i]) / K);
    if (se == 0.0) continue;  // a parameter no sample moves (e.g. a dead unit)
    zmax = std::max(zmax, std::abs(mb[i] - mp[i]) / se);
    ++compared;
  }
  ASSERT_GT(compared, 100);
  // P(max |z| > 4.5) over ~1300 independent normal z's is about 1%; correlated, less.
  EXPECT_LT(zmax, 4.5) << "of " << compared << " coordinates";
  // The projection on the common direction: the same mean within 4 standard errors, and the
  // gradient is not small against its noise (the test has power).
  const Eigen::VectorXd u = (mb + mp).normalized();
  const Vector pb = gb.transpose() * u, pp = gp.transpose() * u;
  const double mpb = pb.mean(), mpp = pp.mean();
  const double vpb = (pb.array() - mpb).square().sum() / (K - 1), vpp = (pp.array() - mpp).square().sum() / (K - 1);
  const double se = std::sqrt((vpb + vpp) / K);
  std::printf("[ measure  ] projected gradient: batch %.4g (sd %.3g), paired %.4g (sd %.3g), z %.2f, max |z| %.2f\n",
              mpb, std::sqrt(vpb), mpp, std::sqrt(vpp), (mpb - mpp) / se, zmax);
  EXPECT_LT(std::abs(mpb - mpp), 4 * se);
  EXPECT_GT(std::abs(mpb), 5 * std::sqrt(vpb / K));
  EXPECT_LT(vpp, 0.5 * vpb);
}

TEST(PairedRollouts, GivesBitwiseIdenticalParametersForOneAndTwoThreads) {
  const System sys(FourPlantScenario());
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 4;
  oa.baseline = ob.baseline = Baseline::kPaired;
  ExpectSameRun(sys, SmallNet(), oa, ob);
  oa.returns = ob.returns = ReturnKind::kScaledCost;
  ExpectSameRun(sys, SmallNet(), oa, ob);
  // It is another estimator than the batch mean's: the same run with it ends elsewhere.
  policy::LearnedPolicy a(sys.layout(), SmallNet()), b(sys.layout(), SmallNet());
  a.Initialize(1);
  b.Initialize(1);
  TrainOptions batch = oa;
  batch.baseline = Baseline::kBatch;
  Trainer(sys, a, oa).Run();
  Trainer(sys, b, batch).Run();
  EXPECT_NE(a.params(), b.params());
}

TEST(PairedRollouts, TrainingBeatsThePolicyItStartsFromOnPairedEpisodes) {
  const System sys(FourPlantScenario());
  policy::LearnedPolicy pol(sys.layout(), SmallNet());
  pol.Initialize(3);
  TrainOptions o = ShortTraining(2);
  o.baseline = Baseline::kPaired;
  const PairedGain g = TrainAndMeasureGain(sys, pol, o, "paired-baseline REINFORCE");
  EXPECT_GT(g.mean, 5 * g.se);
}

// An odd batch: the last episode has no partner and takes the mean of the others' returns as its
// baseline; the run is the same for one and two threads and differs from the even one's.
TEST(PairedRollouts, AnOddBatchRunsWithTheLastEpisodeAgainstTheOthersMean) {
  ScenarioSpec spec = FourPlantScenario();
  spec.train_episodes = 51;  // a chunk of 50 (25 pairs) and one of 1
  const System sys(spec);
  TrainOptions oa = ShortTraining(1), ob = ShortTraining(2);
  oa.iterations = ob.iterations = 4;
  oa.baseline = ob.baseline = Baseline::kPaired;
  ExpectSameRun(sys, SmallNet(), oa, ob);
}

TEST(PairedRollouts, IsRefusedWithACritic) {
  for (const Algorithm alg : {Algorithm::kActorCritic, Algorithm::kPpo}) {
    TrainOptions o;
    o.baseline = Baseline::kPaired;
    o.returns = ReturnKind::kCost;
    o.ac.algorithm = alg;
    EXPECT_THROW(o.Validate(), InputError) << ToString(alg);
  }
  // On the command line: one message naming the key, exit 2, nothing written.
  const std::string scenario = "'" + SourcePath("scenarios/paper-clean.yaml") + "'";
  TempDir tmp;
  struct Case {
    std::string sets, message;
  };
  const Case cases[] = {
      {"--set learner.baseline=paired --set learner.returns=cost --set learner.algorithm=actor-critic",
       "learner.baseline: expected learner.baseline = batch with learner.algorithm = actor-critic (its baseline is the "
       "critic), got paired"},
      {"--set learner.baseline=mirrored", "learner.baseline: expected one of batch, paired, got 'mirrored'"},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunWcs("train " + scenario + " --iterations 1 --quiet --out '" + tmp / "out" + "' " + c.sets);
    EXPECT_EQ(r.exit_code, 2) << c.sets << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp / "out")) << c.sets;
  }
}

TEST(PairedRollouts, LearnerSectionWritesTheBaselineOnlyWhenPaired) {
  const std::string clean = SourcePath("scenarios/paper-clean.yaml");
  const auto paired = formats::ParseLearner(formats::LoadScenario(clean, {"learner.baseline=paired"}), TunedLearner());
  EXPECT_EQ(paired.train.baseline, Baseline::kPaired);
  EXPECT_NE(formats::LearnerYaml(paired).find("\n  baseline: paired\n"), std::string::npos);
  const auto batch = formats::ParseLearner(formats::LoadScenario(clean, {}), TunedLearner());
  EXPECT_EQ(batch.train.baseline, Baseline::kBatch);
  EXPECT_EQ(formats::LearnerYaml(batch).find("\n  baseline:"), std::string::npos);
}

}  // namespace
}  // namespace wcs::rl

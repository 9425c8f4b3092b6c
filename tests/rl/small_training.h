#pragma once
// Fixtures shared by the learner's tests: a small system where the allocation matters, short
// training options, and the measure every "it learns" test asserts on (the paired test-cost gain
// of training on common random numbers, with its standard error).

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "wcs/policy/learned_policy.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"
#include "wcs/rl/simulate.h"

namespace wcs::rl {

/// Four scalar plants of very different instability (alpha 0.2, 0.5, 1.5, 2.5) sharing a small
/// budget (1.5): where the power goes matters, so a policy that learns anything beats the
/// near-equal split it starts from. 100 training episodes, horizons 20.
inline ScenarioSpec FourPlantScenario() {
  ScenarioSpec s = PaperScenario(PaperExperiment::kNoisy);
  s.plants.clear();
  const double alphas[] = {0.2, 0.5, 1.5, 2.5};
  for (int i = 0; i < 4; ++i) s.plants.push_back(PaperPlant("p" + std::to_string(i + 1), alphas[i]));
  s.p_max = 1.5;
  s.train_episodes = 100;
  s.train_horizon = 20;
  s.test_horizon = 20;
  return s;
}

/// 60 iterations from seed 5, Adam 3e-3 -> 3e-4, exploration std 0.5 -> 0.2, no pre-training.
inline TrainOptions ShortTraining(int threads) {
  TrainOptions o;
  o.iterations = 60;
  o.seed = 5;
  o.threads = threads;
  o.learning_rate = 3e-3;
  o.final_learning_rate = 3e-4;
  o.std_initial = 0.5;
  o.std_final = 0.2;
  o.pretrain_iterations = 0;
  return o;
}

/// Mean test cost before and after training and the paired difference before - after, with its
/// standard error (sample standard deviation of the differences / sqrt(n)).
struct PairedGain {
  double before = 0, after = 0, mean = 0, se = 0;
};

/// Trains `pol` (already initialised) with `o` on `sys` and measures it before and after on the
/// same 2000 test episodes (horizon 20, seed 77, 2 threads: common random numbers); prints one
/// "[ measure  ]" line labelled `label`.
inline PairedGain TrainAndMeasureGain(const System& sys, policy::LearnedPolicy& pol, const TrainOptions& o,
                                      const std::string& label) {
  Trainer trainer(sys, pol, o);
  trainer.Prepare();
  SimulationOptions so;
  so.episodes = 2000;
  so.horizon = 20;
  so.seed = 77;
  so.threads = 2;
  const SimulationResult before = Simulate(sys, pol, so);
  for (int k = 0; k < trainer.options().iterations; ++k) trainer.Iterate(k);
  const SimulationResult after = Simulate(sys, pol, so);
  const Vector d = before.cost - after.cost;
  PairedGain g;
  g.before = before.cost.mean();
  g.after = after.cost.mean();
  g.mean = d.mean();
  g.se = std::sqrt((d.array() - g.mean).square().sum() / static_cast<double>(d.size() - 1) / static_cast<double>(d.size()));
  std::printf("[ measure  ] %s: mean test cost before %.1f, after %.1f (paired SE %.1f)\n", label.c_str(), g.before,
              g.after, g.se);
  return g;
}

/// Trains two copies of a `cfg` policy (initialised from seed 1) with `oa` and `ob` (e.g. one and
/// two threads) and expects the same parameters to the bit and the same training history, with a
/// non-zero gradient and no skipped update at every iteration.
inline void ExpectSameRun(const System& sys, const policy::LearnedPolicyConfig& cfg, TrainOptions oa, TrainOptions ob) {
  policy::LearnedPolicy a(sys.layout(), cfg), b(sys.layout(), cfg);
  a.Initialize(1);
  b.Initialize(1);
  const auto ha = Trainer(sys, a, oa).Run();
  const auto hb = Trainer(sys, b, ob).Run();
  ASSERT_EQ(a.params().size(), b.params().size());
  EXPECT_EQ(0, std::memcmp(a.params().data(), b.params().data(), sizeof(double) * a.params().size()));
  ASSERT_EQ(ha.size(), hb.size());
  for (std::size_t i = 0; i < ha.size(); ++i) {
    EXPECT_EQ(ha[i].mean_cost, hb[i].mean_cost);
    EXPECT_EQ(ha[i].grad_norm, hb[i].grad_norm);
    EXPECT_GT(ha[i].grad_norm, 0.0);
    EXPECT_EQ(ha[i].skipped, 0);
  }
}

}  // namespace wcs::rl

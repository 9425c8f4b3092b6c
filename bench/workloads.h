#pragma once
// The workloads behind the benchmarks: shared by the Google Benchmark suite (bench/wcs_benchmarks.cc)
// and the `wcs bench` table (app/cmd_bench.cc), so both measure exactly the same code.
//
// Units: a sample-step is one episode advancing one sample period (with the policy evaluated
// once); a plant-step is one plant of one episode advancing one sample period (sample-steps x m).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "wcs/common/simd.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/reinforce.h"
#include "wcs/rl/scenario.h"

namespace wcs::bench {

/// m damped pendulums (lengths linspace(0.8, 1.6, m)), Ts = 0.05 s, p_max = 0.4 m, in the given
/// dynamics mode; the integrator uses BDF with rtol and atol = rtol * 1e-2.
rl::ScenarioSpec PendulumSpec(int m, rl::Dynamics dynamics, double rtol = 1e-6);
/// PendulumSpec with every pendulum written as an expression plant (model: expression, the
/// formula of scenarios/pendulum-expression.yaml): the same system, through muparser's bytecode.
rl::ScenarioSpec PendulumExpressionSpec(int m, rl::Dynamics dynamics, double rtol = 1e-6);

/// One environment batch stepped under the equal allocation (the policy costs nothing, so this
/// is the simulator alone). Construct once, call Run for `steps` sample periods.
class EnvStepWorkload {
 public:
  EnvStepWorkload(const rl::ScenarioSpec& spec, int batch);
  /// Resets (episodes first_episode...) and runs `steps` Observe+Step pairs.
  void Run(int steps);
  long sample_steps(int steps) const { return static_cast<long>(batch_) * steps; }
  int m() const { return system_->m(); }
  const rl::System& system() const { return *system_; }
  const rl::Environment& env() const { return env_; }

 private:
  std::unique_ptr<rl::System> system_;
  int batch_;
  rl::Environment env_;
  rl::Matrix p_;
  std::uint64_t first_ = 0;
};

/// Forward (and optionally backward) of the paper-noisy network on a batch of random inputs.
class MlpWorkload {
 public:
  explicit MlpWorkload(int batch, int m = 10);
  void Forward();
  void ForwardBackward();
  /// Floating-point operations of one Forward / one Backward (multiply-adds count 2).
  double forward_flops() const;
  double backward_flops() const;

 private:
  policy::Mlp mlp_;
  Eigen::MatrixXd X_, dY_;
  Eigen::VectorXd grad_;
  policy::MlpWorkspace ws_;
};

/// One REINFORCE iteration (rollout of N episodes x T steps, returns, backward, Adam) of the tuned
/// learner (rl::TunedLearner) on rl::PaperScenario(kNoisy, m), after the input normalisation has
/// been fitted (no pre-training).
class TrainWorkload {
 public:
  TrainWorkload(int m, int episodes, int horizon, int threads, std::uint64_t seed = 1,
                policy::MlpPrecision precision = policy::MlpPrecision::kFloat64);
  void Iterate();
  long sample_steps() const { return static_cast<long>(trainer_->episodes()) * trainer_->horizon(); }
  int m() const { return system_->m(); }
  /// Flops of one iteration: network passes only (forward at every rollout step, backward over the
  /// stored batch), multiply-adds counting 2; the simulator, softmax and
  /// RNG are not counted (they are a few percent).
  double flops() const;
  const policy::LearnedPolicy& policy() const { return *policy_; }

 private:
  std::unique_ptr<rl::System> system_;
  std::unique_ptr<policy::LearnedPolicy> policy_;
  std::unique_ptr<rl::Trainer> trainer_;
  int k_ = 0;
};

/// The evaluation of `wcs reproduce` on rl::PaperScenario(kNoisy, m): `episodes` x `horizon` test
/// episodes for the learned policy (the tuned network with untrained weights: the cost of a
/// forward pass does not depend on them) and the three baselines, on common random numbers.
class EvaluateWorkload {
 public:
  EvaluateWorkload(int m, int episodes, int horizon, int threads,
                   policy::MlpPrecision precision = policy::MlpPrecision::kFloat64);
  /// Runs all four policies (or only the one named, if not empty) on the same episodes, the draws
  /// made once for all of them (rl::SimulateAll, as wcs evaluate does).
  void Run(const std::string& only = "");
  /// Runs the named policies together.
  void Run(const std::vector<std::string>& names);
  long sample_steps(int policies) const { return static_cast<long>(episodes_) * horizon_ * policies; }
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::unique_ptr<rl::System> system_;
  std::vector<std::unique_ptr<policy::AllocationPolicy>> policies_;
  std::vector<std::string> names_;
  int episodes_, horizon_, threads_;
};

/// Floating-point operations of forward and backward passes of an MLP with these layer sizes on
/// one sample (backward without the input gradient of the first layer, as in training).
double MlpForwardFlops(const std::vector<int>& sizes);
double MlpBackwardFlops(const std::vector<int>& sizes);

}  // namespace wcs::bench

namespace wcs::bench {

/// Measured peak double-precision rate of one core: `iterations` rounds of independent
/// chains that fill the floating-point pipes, no memory traffic. `isa` is "avx512" (8-wide FMA),
/// "avx2" (4-wide FMA), "scalar" (1-wide FMA: the scalar target's instructions; avx2 and scalar
/// need a CPU with AVX2 + FMA, avx512 one with AVX-512, else they return 0) or "sse2" (2-wide
/// mul and add, no FMA: the x86-64 baseline). Returns the flops executed.
double PeakFlopKernel(const std::string& isa, long iterations);
/// The peak kernel of a kernel target (wcs/common/simd.h): its name for PeakFlopKernel.
std::string PeakKernelOf(simd::Target t);
/// Whether this CPU can run the "avx512" kernel.
bool HasAvx512();

}  // namespace wcs::bench

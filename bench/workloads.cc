#include "bench/workloads.h"

#include <algorithm>

#include <cmath>

#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "wcs/plants/expression_plant.h"
#include "wcs/plants/plant.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/simulate.h"

namespace wcs::bench {

namespace {

double Linspace(double a, double b, int i, int m) { return m == 1 ? a : a + (b - a) * i / (m - 1); }

rl::ScenarioSpec NoisyScenario(int m) { return rl::PaperScenario(rl::PaperExperiment::kNoisy, m); }

// The network of `wcs train` / `wcs reproduce paper-noisy` (the tuned preset) in `precision`.
policy::LearnedPolicyConfig TunedPolicyConfig(policy::MlpPrecision precision) {
  policy::LearnedPolicyConfig c = rl::TunedLearner().policy;
  c.precision = precision;
  return c;
}

}  // namespace

rl::ScenarioSpec PendulumSpec(int m, rl::Dynamics dynamics, double rtol) {
  rl::ScenarioSpec s;
  s.name = "pendulum-m" + std::to_string(m);
  s.sample_period = 0.05;
  s.dynamics = dynamics;
  s.p_max = 0.4 * m;
  for (int i = 0; i < m; ++i) {
    rl::PlantSpec p;
    p.name = "pend" + std::to_string(i + 1);
    plants::PendulumParams pp;
    pp.length = Linspace(0.8, 1.6, i, m);
    p.plant = std::make_shared<plants::PendulumPlant>(pp);
    p.controller_Q = Eigen::Vector2d(1.0, 0.1).asDiagonal();
    p.controller_R = rl::Matrix::Constant(1, 1, 0.1);
    p.process_noise = Eigen::Vector2d(1e-4, 1e-3).asDiagonal();
    p.initial_covariance = Eigen::Vector2d(0.01, 0.01).asDiagonal();
    p.cost_Q = Eigen::Vector2d(1.0, 0.1).asDiagonal();
    s.plants.push_back(p);
  }
  s.integrator.method = plants::IntegratorOptions::Method::kBdf;
  s.integrator.rtol = rtol;
  s.integrator.atol = rtol * 1e-2;
  s.train_episodes = 300;
  s.train_horizon = 20;
  s.test_episodes = 300;
  s.test_horizon = 60;
  return s;
}

rl::ScenarioSpec PendulumExpressionSpec(int m, rl::Dynamics dynamics, double rtol) {
  rl::ScenarioSpec s = PendulumSpec(m, dynamics, rtol);
  s.name = "pendulum-expression-m" + std::to_string(m);
  for (int i = 0; i < m; ++i) {
    plants::ExpressionModel e;
    e.states = {"theta", "omega"};
    e.inputs = {"torque"};
    e.params = {{"g", 9.81}, {"l", Linspace(0.8, 1.6, i, m)}, {"m", 1.0}, {"b", 0.1}};
    e.f = {"omega", "g/l*sin(theta) - b/(m*l^2)*omega + torque/(m*l^2)"};
    e.dfdx = {{"0", "1"}, {"g/l*cos(theta)", "-b/(m*l^2)"}};
    e.dfdu = {{"0"}, {"1/(m*l^2)"}};
    s.plants[static_cast<std::size_t>(i)].plant = std::make_shared<plants::ExpressionPlant>(e, s.plants[static_cast<std::size_t>(i)].name);
  }
  return s;
}

// --- environment ------------------------------------------------------------------------------

EnvStepWorkload::EnvStepWorkload(const rl::ScenarioSpec& spec, int batch)
    : system_(std::make_unique<rl::System>(spec)), batch_(batch), env_(*system_, batch) {
  p_ = rl::Matrix::Constant(system_->m(), batch, system_->spec().p_max / system_->m());
}

void EnvStepWorkload::Run(int steps) {
  env_.Reset(7, first_, batch_);
  first_ += batch_;
  for (int t = 0; t < steps; ++t) {
    env_.Observe();
    env_.Step(p_);
  }
}

// --- network ----------------------------------------------------------------------------------

double MlpForwardFlops(const std::vector<int>& sizes) {
  double f = 0.0;
  for (std::size_t l = 1; l < sizes.size(); ++l) f += 2.0 * sizes[l] * sizes[l - 1] + sizes[l];
  return f;
}

double MlpBackwardFlops(const std::vector<int>& sizes) {
  double f = 0.0;
  for (std::size_t l = 1; l < sizes.size(); ++l) {
    f += 2.0 * sizes[l] * sizes[l - 1] + sizes[l];    // dW = delta input', db
    if (l > 1) f += 2.0 * sizes[l] * sizes[l - 1];    // delta of the layer below
  }
  return f;
}

MlpWorkload::MlpWorkload(int batch, int m) : mlp_(policy::Mlp::LayerSizes(2 * m + 1, m, {64, 64})) {
  policy::MlpInit init;
  init.seed = 3;
  mlp_.Initialize(init);
  random::RandomStream rs(3, random::Purpose::kTest, 0, 0);
  X_.resize(mlp_.input_dim(), batch);
  for (Eigen::Index i = 0; i < X_.size(); ++i) X_.data()[i] = rs.Normal();
  dY_.resize(mlp_.output_dim(), batch);
  for (Eigen::Index i = 0; i < dY_.size(); ++i) dY_.data()[i] = rs.Normal();
  grad_.setZero(mlp_.num_params());
}

void MlpWorkload::Forward() { mlp_.Forward(X_, &ws_); }

void MlpWorkload::ForwardBackward() {
  mlp_.Forward(X_, &ws_);
  mlp_.Backward(dY_, &ws_, grad_);
}

double MlpWorkload::forward_flops() const { return MlpForwardFlops(mlp_.layer_sizes()) * X_.cols(); }
double MlpWorkload::backward_flops() const { return MlpBackwardFlops(mlp_.layer_sizes()) * X_.cols(); }

// --- training ---------------------------------------------------------------------------------

TrainWorkload::TrainWorkload(int m, int episodes, int horizon, int threads, std::uint64_t seed,
                             policy::MlpPrecision precision)
    : system_(std::make_unique<rl::System>(NoisyScenario(m))) {
  policy_ = std::make_unique<policy::LearnedPolicy>(system_->layout(), TunedPolicyConfig(precision));
  policy_->Initialize(seed);
  rl::TrainOptions o = rl::TunedLearner().train;
  o.iterations = 1000000;  // the schedules barely move over a benchmark's iterations
  o.episodes = episodes;
  o.horizon = horizon;
  o.threads = threads;
  o.seed = seed;
  o.pretrain_iterations = 0;
  trainer_ = std::make_unique<rl::Trainer>(*system_, *policy_, o);
  trainer_->Prepare();
}

void TrainWorkload::Iterate() { trainer_->Iterate(k_++); }

double TrainWorkload::flops() const {
  const auto& sizes = policy_->network().layer_sizes();
  return static_cast<double>(sample_steps()) * (MlpForwardFlops(sizes) + MlpBackwardFlops(sizes));
}

// --- evaluation -------------------------------------------------------------------------------

EvaluateWorkload::EvaluateWorkload(int m, int episodes, int horizon, int threads, policy::MlpPrecision precision)
    : system_(std::make_unique<rl::System>(NoisyScenario(m))), episodes_(episodes), horizon_(horizon), threads_(threads) {
  auto learned = std::make_unique<policy::LearnedPolicy>(system_->layout(), TunedPolicyConfig(precision));
  learned->Initialize(1);
  policies_.push_back(std::move(learned));
  for (const auto& name : rl::BuiltinPolicyNames()) policies_.push_back(rl::MakePolicy(name, *system_));
  for (const auto& p : policies_) names_.push_back(p->name());
}

void EvaluateWorkload::Run(const std::string& only) {
  if (only.empty()) {
    Run(names_);
  } else {
    Run(std::vector<std::string>{only});
  }
}

void EvaluateWorkload::Run(const std::vector<std::string>& names) {
  rl::SimulationOptions so;
  so.episodes = episodes_;
  so.horizon = horizon_;
  so.seed = 1;
  so.threads = threads_;
  // As wcs evaluate does: every policy on the same episodes, the draws made once (SimulateAll).
  std::vector<const policy::AllocationPolicy*> run;
  for (const auto& p : policies_)
    if (std::find(names.begin(), names.end(), p->name()) != names.end()) run.push_back(p.get());
  WCS_CHECK(!run.empty(), "evaluation workload: no such policy");
  for (const rl::SimulationResult& r : rl::SimulateAll(*system_, run, so))
    WCS_CHECK(r.cost.size() == episodes_, "evaluation returned the wrong number of episodes");
}

}  // namespace wcs::bench

// --- peak rate ----------------------------------------------------------------------------------

#include <immintrin.h>

#include "wcs/common/simd.h"

namespace wcs::bench {

namespace {

// 12 independent accumulator pairs: enough to cover the add/mul latency (3-4 cycles) times the
// number of pipes. Each round does 12 mul and 12 add on 2-wide vectors = 48 flops.
double PeakSse2(long iterations) {
  __m128d a[12], m[12];
  const __m128d x = _mm_set1_pd(1.0000001), y = _mm_set1_pd(0.9999999), z = _mm_set1_pd(1e-9);
  for (int i = 0; i < 12; ++i) {
    a[i] = _mm_set1_pd(i);
    m[i] = _mm_set1_pd(1.0 + i * 1e-3);
  }
  for (long it = 0; it < iterations; ++it) {
    for (int i = 0; i < 12; ++i) {
      m[i] = _mm_mul_pd(m[i], (i & 1) ? x : y);
      a[i] = _mm_add_pd(a[i], z);
    }
  }
  __m128d s = _mm_setzero_pd();
  for (int i = 0; i < 12; ++i) s = _mm_add_pd(s, _mm_add_pd(a[i], m[i]));
  volatile double sink = _mm_cvtsd_f64(s);
  (void)sink;
  return 48.0 * iterations;
}

// 12 independent FMA chains of a target's vectors: 12 FMAs of `lanes` doubles, 2 flops each, per
// round. The chains (4-cycle latency, 2 pipes) keep both FMA pipes busy.
__attribute__((target("avx512f,fma"))) double PeakAvx512(long iterations) {
  __m512d a[12];
  const __m512d x = _mm512_set1_pd(0.9999999), y = _mm512_set1_pd(1e-9);
  for (int i = 0; i < 12; ++i) a[i] = _mm512_set1_pd(i);
  for (long it = 0; it < iterations; ++it)
    for (int i = 0; i < 12; ++i) a[i] = _mm512_fmadd_pd(a[i], x, y);
  __m512d s = _mm512_setzero_pd();
  for (int i = 0; i < 12; ++i) s = _mm512_add_pd(s, a[i]);
  double lanes[8];
  _mm512_storeu_pd(lanes, s);  // (not _mm512_reduce_add_pd: GCC 12 warns inside its header)
  volatile double sink = lanes[0] + lanes[7];
  (void)sink;
  return 12.0 * 16.0 * iterations;  // 12 FMAs of 8 lanes, 2 flops each
}

__attribute__((target("avx2,fma"))) double PeakAvx2(long iterations) {
  __m256d a[12];
  const __m256d x = _mm256_set1_pd(0.9999999), y = _mm256_set1_pd(1e-9);
  for (int i = 0; i < 12; ++i) a[i] = _mm256_set1_pd(i);
  for (long it = 0; it < iterations; ++it)
    for (int i = 0; i < 12; ++i) a[i] = _mm256_fmadd_pd(a[i], x, y);
  __m256d s = _mm256_setzero_pd();
  for (int i = 0; i < 12; ++i) s = _mm256_add_pd(s, a[i]);
  double lanes[4];
  _mm256_storeu_pd(lanes, s);
  volatile double sink = lanes[0] + lanes[3];
  (void)sink;
  return 12.0 * 8.0 * iterations;  // 12 FMAs of 4 lanes, 2 flops each
}

// The scalar target's instructions: one double per FMA (vfmadd...sd).
__attribute__((target("fma"))) double PeakScalar(long iterations) {
  __m128d a[12];
  const __m128d x = _mm_set_sd(0.9999999), y = _mm_set_sd(1e-9);
  for (int i = 0; i < 12; ++i) a[i] = _mm_set_sd(i);
  for (long it = 0; it < iterations; ++it)
    for (int i = 0; i < 12; ++i) a[i] = _mm_fmadd_sd(a[i], x, y);
  double s = 0;
  for (int i = 0; i < 12; ++i) s += _mm_cvtsd_f64(a[i]);
  volatile double sink = s;
  (void)sink;
  return 12.0 * 2.0 * iterations;  // 12 FMAs of 1 lane, 2 flops each
}

}  // namespace

bool HasAvx512() { return simd::Best() == simd::Target::kAvx512; }

std::string PeakKernelOf(simd::Target t) {
  switch (t) {
    case simd::Target::kAvx512: return "avx512";
    case simd::Target::kAvx2: return "avx2";
    case simd::Target::kScalar: break;
  }
  return "scalar";
}

double PeakFlopKernel(const std::string& isa, long iterations) {
  if (isa == "sse2") return PeakSse2(iterations);
  const simd::Target best = simd::Best();
  if (isa == "scalar") return best >= simd::Target::kAvx2 ? PeakScalar(iterations) : 0.0;
  if (isa == "avx2") return best >= simd::Target::kAvx2 ? PeakAvx2(iterations) : 0.0;
  if (isa == "avx512") return best >= simd::Target::kAvx512 ? PeakAvx512(iterations) : 0.0;
  throw InputError("peak kernel: expected sse2, scalar, avx2 or avx512, got '" + isa + "'");
}

}  // namespace wcs::bench

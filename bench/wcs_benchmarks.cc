// Google Benchmark suite of wcs (docs/performance.md). Run: build/bench/wcs_benchmarks
// Counters: sample_steps/s (episodes x steps per second), plant_steps/s (x m), FLOP/s where the
// workload has a flop count. Threads default to 2 (the reference machine's cores); override with
// WCS_BENCH_THREADS.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench/workloads.h"
#include "wcs/common/allocator.h"
#include "wcs/common/random.h"
#include "wcs/common/simd.h"
#include "wcs/policy/myopic_optimal.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/vector_env.h"
#include "rl/scalar_step.h"

namespace {

using wcs::bench::EnvStepWorkload;
using wcs::bench::EvaluateWorkload;
using wcs::bench::MlpWorkload;
using wcs::bench::TrainWorkload;
using wcs::rl::Dynamics;

// The benchmarks run with the allocator settings of the wcs program (common/allocator.h).
const bool kAllocatorSet = (wcs::KeepFreedMemory(), true);

int Threads() {
  if (const char* s = std::getenv("WCS_BENCH_THREADS")) return std::max(1, std::atoi(s));
  return 2;
}

void Rates(benchmark::State& state, double sample_steps, int m) {
  state.counters["sample_steps/s"] = benchmark::Counter(sample_steps, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["plant_steps/s"] = benchmark::Counter(sample_steps * m, benchmark::Counter::kIsIterationInvariantRate);
}

// One environment step per episode of a batch; arg 0: batch size, arg 1: plants m.
template <int kMode>
void BM_EnvStep(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0)), m = static_cast<int>(state.range(1));
  constexpr int kSteps = 10;
  wcs::rl::ScenarioSpec spec = kMode == 0 ? wcs::rl::PaperScenario(wcs::rl::PaperExperiment::kNoisy, m)
                                          : wcs::bench::PendulumSpec(m, kMode == 1 ? Dynamics::kLinearised
                                                                                   : Dynamics::kNonlinear);
  if (kMode == 3) spec.integrator.method = wcs::plants::IntegratorOptions::Method::kAdams;
  EnvStepWorkload w(spec, batch);
  for (auto _ : state) w.Run(kSteps);
  Rates(state, static_cast<double>(w.sample_steps(kSteps)), m);
  if (kMode >= 2) {
    const double intervals = static_cast<double>(state.iterations()) * kSteps;
    state.counters["cvode_steps/interval"] = static_cast<double>(w.env().integrator_stats().steps) / intervals;
    state.counters["rhs/interval"] = static_cast<double>(w.env().integrator_stats().rhs_evals) / intervals;
  }
}
void BM_EnvStepLinear(benchmark::State& s) { BM_EnvStep<0>(s); }
void BM_EnvStepLinearised(benchmark::State& s) { BM_EnvStep<1>(s); }
void BM_EnvStepNonlinear(benchmark::State& s) { BM_EnvStep<2>(s); }
void BM_EnvStepNonlinearAdams(benchmark::State& s) { BM_EnvStep<3>(s); }
BENCHMARK(BM_EnvStepLinear)->ArgsProduct({{1, 16, 128, 1024}, {10}})->ArgsProduct({{128}, {100, 1000}});
BENCHMARK(BM_EnvStepLinearised)->ArgsProduct({{1, 16, 128}, {10}})->Args({300, 10});
BENCHMARK(BM_EnvStepNonlinear)->ArgsProduct({{1, 16, 128}, {10}})->Args({300, 10});
BENCHMARK(BM_EnvStepNonlinearAdams)->ArgsProduct({{1, 16, 128}, {10}})->Args({300, 10});

// rl::VectorEnv (the environment behind the Python wcs.VectorEnv) on paper-noisy: one step of
// every environment with the equal allocation, writing every output the Python layer returns;
// arg: environments. The Python benchmark bench/python/vector_env_bench.py measures the binding
// on the same work.
void BM_VectorEnvStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const wcs::rl::System sys(wcs::rl::PaperScenario(wcs::rl::PaperExperiment::kNoisy));
  wcs::rl::VectorEnv env(sys, {n, 1, 1 << 30, Threads()});
  const int m = sys.m(), nx = sys.state_dim();
  std::vector<double> x_obs(nx * n), h_obs(m * n), x(nx * n), h(m * n), success(m * n), u(m * n), reward(n);
  std::vector<std::int64_t> episode(n);
  std::unique_ptr<bool[]> terminated(new bool[n]), truncated(new bool[n]);
  wcs::rl::VectorEnvOutput o;
  o.x_obs = x_obs.data();
  o.h_obs = h_obs.data();
  o.x = x.data();
  o.h = h.data();
  o.success = success.data();
  o.u = u.data();
  o.reward = reward.data();
  o.episode = episode.data();
  o.terminated = terminated.get();
  o.truncated = truncated.get();
  const std::vector<double> p(static_cast<std::size_t>(m) * n, sys.spec().p_max / m);
  env.Reset(nullptr, o);
  for (auto _ : state) env.Step(p.data(), o);
  Rates(state, static_cast<double>(n), m);
}
BENCHMARK(BM_VectorEnvStep)->Arg(512)->Arg(4096)->UseRealTime();

void BM_MlpForward(benchmark::State& state) {
  MlpWorkload w(static_cast<int>(state.range(0)));
  for (auto _ : state) w.Forward();
  state.counters["FLOP/s"] = benchmark::Counter(w.forward_flops(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(state.range(0)), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MlpForward)->Arg(1)->Arg(50)->Arg(250)->Arg(1000)->Arg(4000);

void BM_MlpForwardBackward(benchmark::State& state) {
  MlpWorkload w(static_cast<int>(state.range(0)));
  for (auto _ : state) w.ForwardBackward();
  state.counters["FLOP/s"] = benchmark::Counter(w.forward_flops() + w.backward_flops(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(state.range(0)), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MlpForwardBackward)->Arg(1)->Arg(50)->Arg(250)->Arg(500)->Arg(1000)->Arg(4000);

// One REINFORCE iteration on paper-noisy with m plants; args: m, episodes, horizon.
void BM_TrainIteration(benchmark::State& state) {
  TrainWorkload w(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), static_cast<int>(state.range(2)), Threads());
  w.Iterate();  // first iteration allocates the workspaces
  for (auto _ : state) w.Iterate();
  Rates(state, static_cast<double>(w.sample_steps()), w.m());
  state.counters["FLOP/s"] = benchmark::Counter(w.flops(), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_TrainIteration)
    ->Args({10, 300, 10})
    ->Args({10, 300, 40})
    ->Args({10, 30, 10})
    ->Args({10, 3000, 10})
    ->Args({100, 300, 10})
    ->Args({1000, 300, 10})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Evaluation: 2000 test episodes x 40 steps for the four policies of `wcs reproduce`.
void BM_Evaluate(benchmark::State& state) {
  EvaluateWorkload w(10, 2000, 40, Threads());
  for (auto _ : state) w.Run();
  Rates(state, static_cast<double>(w.sample_steps(4)), 10);
}
BENCHMARK(BM_Evaluate)->UseRealTime()->Unit(benchmark::kMillisecond);

// The myopic-optimal water-filling of one sample instant (policy::MyopicOptimalPolicy::WaterFill)
// for m plants: 1024 instances with h ~ Exp(1) and D = M d^2 spread over several decades, as in
// an evaluation; counter: instants/s.
void BM_WaterFill(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  constexpr int kInstances = 1024;
  wcs::random::RandomStream rs(3, wcs::random::Purpose::kTest, 0, 0);
  std::vector<double> h(std::size_t{kInstances} * m), D(h.size()), p(m);
  for (std::size_t i = 0; i < h.size(); ++i) {
    h[i] = rs.Exponential();
    const double d = 3.0 * rs.Normal();
    D[i] = 0.8 * d * d;
  }
  for (auto _ : state) {
    for (int n = 0; n < kInstances; ++n) {
      wcs::policy::MyopicOptimalPolicy::WaterFill(h.data() + static_cast<std::size_t>(n) * m, D.data() + static_cast<std::size_t>(n) * m, m, 1.0 * m,
                                                  p.data());
      benchmark::DoNotOptimize(p.data());
    }
  }
  state.counters["instants/s"] = benchmark::Counter(kInstances, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WaterFill)->Arg(10)->Arg(30)->Arg(100);

// The same 1024 instants water-filled as columns of one m x 1024 block
// (MyopicOptimalPolicy::WaterFillColumns: episodes in the vector lanes on avx2 and avx512, the
// per-column WaterFill on scalar and beyond 32 plants; WCS_SIMD_TARGET chooses); counter: instants/s.
void BM_WaterFillColumns(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  constexpr int kInstances = 1024;
  wcs::random::RandomStream rs(3, wcs::random::Purpose::kTest, 0, 0);
  std::vector<double> h(std::size_t{kInstances} * m), D(h.size()), p(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    h[i] = rs.Exponential();
    const double d = 3.0 * rs.Normal();
    D[i] = 0.8 * d * d;
  }
  for (auto _ : state) {
    wcs::policy::MyopicOptimalPolicy::WaterFillColumns(h.data(), m, D.data(), m, m, kInstances, 1.0 * m, p.data(), m);
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["instants/s"] = benchmark::Counter(kInstances, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WaterFillColumns)->Arg(10)->Arg(30)->Arg(100);

// The all-scalar step's loops alone (rl/scalar_step.h, Environment::StepScalarDiscrete without
// the draws and the divergence check): 1024 episodes of m paper plants on the kernel of the
// target WCS_SIMD_TARGET chooses (scalar: the library's baseline copy); counter: plant_steps/s.
void BM_ScalarStepKernel(benchmark::State& state) {
  namespace ss = wcs::rl::scalar_step;
  const int m = static_cast<int>(state.range(0));
  constexpr int kEpisodes = 1024;
  wcs::random::RandomStream rs(5, wcs::random::Purpose::kTest, 0, 0);
  auto vec = [&](std::size_t n, double lo, double hi) {
    std::vector<double> v(n);
    for (double& x : v) x = lo + (hi - lo) * rs.Uniform();
    return v;
  };
  const std::size_t mn = std::size_t{kEpisodes} * m;
  const std::vector<double> kneg = vec(m, -3.0, -1.0), x0(m, 0.0), u0(m, 0.0), a = vec(m, 1.05, 1.22),
                            b = vec(m, 0.1, 0.11), w(m, 1.0), q(m, 1.0);
  std::vector<double> x = vec(mn, -2.0, 2.0), xc = x, h = vec(mn, 0.0, 3.0), p = vec(mn, 0.0, 0.6),
                      draw = vec(mn, 0.0, 2.0), noise = vec(mn, -1.0, 1.0), succ(mn), applied(mn), last(mn),
                      cmd(mn), next(mn), cost(kEpisodes);
  const std::vector<unsigned char> diverged(kEpisodes, 0);
  const ss::Plants plants{m, false, kneg.data(), x0.data(), u0.data(), a.data(), b.data(), w.data(), q.data()};
  const ss::Batch batch{kEpisodes,   x.data(),      xc.data(),      h.data(),      p.data(),
                        m,           draw.data(),   noise.data(),   succ.data(),   applied.data(),
                        last.data(), cmd.data(),    next.data(),    diverged.data(), cost.data()};
  const wcs::simd::Target target = wcs::simd::Active();
  for (auto _ : state) {
    switch (target) {
      case wcs::simd::Target::kAvx512: ss::avx512::Step(plants, batch); break;
      case wcs::simd::Target::kAvx2: ss::avx2::Step(plants, batch); break;
      default: ss::Episodes(plants, batch); break;
    }
    for (double& v : x) v *= 0.5;  // keep the states bounded from one iteration to the next
    benchmark::DoNotOptimize(cost.data());
  }
  state.SetLabel(wcs::simd::Name(target));
  Rates(state, kEpisodes, m);
}
BENCHMARK(BM_ScalarStepKernel)->Arg(10)->Arg(100);

// Random draws as the simulator takes them (random::Normals / Exponentials): one step of `streams`
// episode streams, `len` draws each; counter: draws/s.
template <bool kNormal>
void BM_Draws(benchmark::State& state) {
  const int streams = static_cast<int>(state.range(0)), len = static_cast<int>(state.range(1));
  std::vector<wcs::random::EpisodeKey> keys(streams);
  for (int e = 0; e < streams; ++e) keys[e] = wcs::random::EpisodeKey(1, wcs::random::Purpose::kTest, e);
  std::vector<double> out(static_cast<std::size_t>(streams) * len);
  std::uint64_t step = 0;
  for (auto _ : state) {
    if (kNormal) wcs::random::Normals(keys.data(), step++, streams, len, out.data(), len);
    else wcs::random::Exponentials(keys.data(), step++, streams, len, out.data(), len);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["draws/s"] = benchmark::Counter(static_cast<double>(streams) * len, benchmark::Counter::kIsIterationInvariantRate);
}
void BM_Normals(benchmark::State& s) { BM_Draws<true>(s); }
void BM_Exponentials(benchmark::State& s) { BM_Draws<false>(s); }
BENCHMARK(BM_Normals)->Args({50, 10})->Args({1, 1000});
BENCHMARK(BM_Exponentials)->Args({50, 10})->Args({1, 1000});

// Simulation alone (equal allocation) against the number of plants: 300 episodes x 10 steps.
void BM_SimulationScaling(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  EnvStepWorkload w(wcs::rl::PaperScenario(wcs::rl::PaperExperiment::kNoisy, m), 300);
  for (auto _ : state) w.Run(10);
  Rates(state, static_cast<double>(w.sample_steps(10)), m);
}
BENCHMARK(BM_SimulationScaling)->Arg(10)->Arg(30)->Arg(100)->Arg(300)->Arg(1000)->Unit(benchmark::kMillisecond);

// Peak double-precision rate of one core: 0 = the x86-64 baseline's SSE2 mul + add, 1 = scalar
// FMA, 2 = AVX2 FMA, 3 = AVX-512 FMA (skipped where the CPU lacks them).
void BM_PeakFlops(benchmark::State& state) {
  static const char* const kIsa[] = {"sse2", "scalar", "avx2", "avx512"};
  const std::string isa = kIsa[state.range(0)];
  if (wcs::bench::PeakFlopKernel(isa, 1) == 0) {
    state.SkipWithError(("this CPU does not run the " + isa + " kernel").c_str());
    return;
  }
  state.SetLabel(isa);
  constexpr long kIters = 10000000;
  double flops = 0;
  for (auto _ : state) flops = wcs::bench::PeakFlopKernel(isa, kIters);
  state.counters["FLOP/s"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PeakFlops)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

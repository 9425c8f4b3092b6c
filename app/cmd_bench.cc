// wcs bench: the benchmark table of docs/performance.md (the same workloads as the Google
// Benchmark suite bench/wcs_benchmarks), in sample-steps/s and plant-steps/s.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "app/cli_util.h"
#include "app/commands.h"
#include "bench/workloads.h"
#include "wcs/common/check.h"
#include "wcs/common/simd.h"
#include "wcs/formats/output.h"
#include "wcs/rl/presets.h"

namespace wcs::app {

namespace {

// Median wall time of `repeats` runs of `body` after one warm-up run, and at least `min_seconds`
// of measuring in total.
double MedianSeconds(const std::function<void()>& body, int repeats, double min_seconds) {
  body();
  std::vector<double> t;
  double total = 0.0;
  while (static_cast<int>(t.size()) < repeats || total < min_seconds) {
    const auto a = std::chrono::steady_clock::now();
    body();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    t.push_back(s);
    total += s;
    if (t.size() >= 1000) break;
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

struct Row {
  std::string name;
  double seconds;      // per run
  double sample_steps; // per run
  int m;
  double flops;        // per run, 0 if not counted
};

}  // namespace

int RunBench(const Args& args) {
  po::options_description options("options");
  int threads = 2;
  int repeats = 5;
  double min_time = 0.5;
  std::string only, csv, precision = "float64";
  options.add_options()
      ("threads", po::value(&threads)->default_value(threads), "worker threads of the training and evaluation rows")
      ("repeats", po::value(&repeats)->default_value(repeats), "timed runs per row (the median is reported)")
      ("min-time", po::value(&min_time)->default_value(min_time), "least seconds of timed runs per row")
      ("only", po::value(&only), "run only the rows whose name contains this text")
      ("csv", po::value(&csv), "also write the table as CSV to this file")
      ("precision", po::value(&precision)->default_value(precision),
       "network arithmetic of the training and evaluation rows: float64 or float32");
  po::positional_options_description positional;
  po::variables_map vm;
  if (!ParseCommandLine("bench", "[--threads K] [--precision P] [--only TEXT] [--csv FILE]", args, options, positional, vm)) return 0;
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  WCS_REQUIRE(repeats >= 1 && repeats <= 1000, "--repeats must be in [1, 1000], got " << repeats);
  WCS_REQUIRE(min_time >= 0 && min_time <= 600, "--min-time must be in [0, 600], got " << min_time);
  WCS_REQUIRE(precision == "float64" || precision == "float32",
              "--precision: expected float64 or float32, got '" << precision << "'");
  const policy::MlpPrecision prec = precision == "float32" ? policy::MlpPrecision::kFloat32 : policy::MlpPrecision::kFloat64;

  std::vector<Row> rows;
  auto want = [&](const std::string& name) { return only.empty() || name.find(only) != std::string::npos; };
  auto add = [&](const std::string& name, int m, double sample_steps, double flops, const std::function<void()>& body) {
    if (!want(name)) return;
    const double s = MedianSeconds(body, repeats, min_time);
    rows.push_back({name, s, sample_steps, m, flops});
    std::fprintf(stderr, "  %-44s %10.4f ms\n", name.c_str(), 1e3 * s);
  };
  const unsigned hw = std::thread::hardware_concurrency();
  std::fprintf(stderr, "wcs bench on %u hardware threads, %d worker threads\n", hw, threads);

  // Peak double-precision rate of one core (no memory traffic) with the instructions of the
  // kernels' target in use (wcs/common/simd.h), for the share-of-peak column.
  const std::string target = simd::ActiveName();
  const std::string peak_name = "peak-flops one core " + bench::PeakKernelOf(simd::Active());
  std::fprintf(stderr, "kernels: target %s (this CPU runs up to %s; WCS_SIMD_TARGET chooses a lower one)\n", target.c_str(),
               simd::Name(simd::Best()));
  if (want(peak_name)) {
    const std::string isa = bench::PeakKernelOf(simd::Active());
    constexpr long kIters = 20000000;
    const double flops = bench::PeakFlopKernel(isa, 1) * kIters;  // flops per kernel round x rounds
    add(peak_name, 0, 0, flops, [&] { bench::PeakFlopKernel(isa, kIters); });
  }
  // Environment step alone (equal allocation), one thread, per dynamics mode and batch size.
  using rl::Dynamics;
  for (int batch : {1, 16, 128, 1024}) {
    const std::string name = "env-step linear m=10 batch=" + std::to_string(batch);
    if (!want(name)) continue;
    bench::EnvStepWorkload w(rl::PaperScenario(rl::PaperExperiment::kNoisy, 10), batch);
    add(name, 10, static_cast<double>(w.sample_steps(10)), 0, [&] { w.Run(10); });
  }
  for (const auto& [dyn, label] : {std::pair{Dynamics::kLinearised, "linearised"}, std::pair{Dynamics::kNonlinear, "nonlinear-bdf"},
                                   std::pair{Dynamics::kNonlinear, "nonlinear-adams"}}) {
    const std::string name = std::string("env-step pendulum ") + label + " m=10 batch=300";
    if (!want(name)) continue;
    rl::ScenarioSpec spec = bench::PendulumSpec(10, dyn, 1e-6);
    if (std::string(label) == "nonlinear-adams") spec.integrator.method = plants::IntegratorOptions::Method::kAdams;
    bench::EnvStepWorkload w(spec, 300);
    add(name, 10, static_cast<double>(w.sample_steps(10)), 0, [&] { w.Run(10); });
  }
  // The same pendulums as expression plants (muparser bytecode, run as a batched tape).
  for (const auto& [dyn, label] : {std::pair{Dynamics::kNonlinear, "nonlinear-bdf"}, std::pair{Dynamics::kNonlinear, "nonlinear-adams"}}) {
    const std::string name = std::string("env-step pendulum-expression ") + label + " m=10 batch=300";
    if (!want(name)) continue;
    rl::ScenarioSpec spec = bench::PendulumExpressionSpec(10, dyn, 1e-6);
    if (std::string(label) == "nonlinear-adams") spec.integrator.method = plants::IntegratorOptions::Method::kAdams;
    bench::EnvStepWorkload w(spec, 300);
    add(name, 10, static_cast<double>(w.sample_steps(10)), 0, [&] { w.Run(10); });
  }
  // The network alone, one thread.
  for (int batch : {50, 500}) {
    const std::string name = "mlp forward+backward batch=" + std::to_string(batch);
    if (!want(name)) continue;
    bench::MlpWorkload w(batch);
    add(name, 0, batch, w.forward_flops() + w.backward_flops(), [&] { w.ForwardBackward(); });  // samples, no plants
  }
  // Training iterations and evaluation on `threads` threads.
  for (const auto& [m, N, T] : {std::tuple{10, 300, 10}, std::tuple{10, 300, 40}, std::tuple{100, 300, 10}, std::tuple{1000, 300, 10}}) {
    const std::string name = "train-iteration paper-noisy m=" + std::to_string(m) + " N=" + std::to_string(N) + " T=" + std::to_string(T);
    if (!want(name)) continue;
    bench::TrainWorkload w(m, N, T, threads, 1, prec);
    add(name, m, static_cast<double>(w.sample_steps()), w.flops(), [&] { w.Iterate(); });
  }
  if (want("evaluate paper-noisy 2000x40 four policies") || want("evaluate paper-noisy 2000x40 baselines")) {
    bench::EvaluateWorkload w(10, 2000, 40, threads, prec);
    add("evaluate paper-noisy 2000x40 four policies", 10, static_cast<double>(w.sample_steps(4)), 0, [&] { w.Run(); });
    add("evaluate paper-noisy 2000x40 baselines", 10, static_cast<double>(w.sample_steps(3)), 0, [&] {
      w.Run(std::vector<std::string>{"equal", "control-aware", "myopic-optimal"});
    });
  }
  // Simulation against the number of plants (300 episodes x 10 steps, one thread).
  for (int m : {10, 30, 100, 300, 1000}) {
    const std::string name = "simulate m=" + std::to_string(m) + " 300x10";
    if (!want(name)) continue;
    bench::EnvStepWorkload w(rl::PaperScenario(rl::PaperExperiment::kNoisy, m), 300);
    add(name, m, static_cast<double>(w.sample_steps(10)), 0, [&] { w.Run(10); });
  }

  std::printf("wcs bench: %u hardware threads; training and evaluation rows on %d threads (network in %s), others on 1; "
              "kernels: %s\n",
              hw, threads, precision.c_str(), target.c_str());
  std::printf("%-46s %12s %16s %16s %10s\n", "workload", "ms/run", "sample-steps/s", "plant-steps/s", "GFLOP/s");
  std::string out = "workload,m,seconds_per_run,sample_steps_per_run,sample_steps_per_s,plant_steps_per_s,gflop_per_s\n";
  for (const Row& r : rows) {
    const double rate = r.sample_steps / r.seconds;  // 0 for the peak rows
    char gf[32] = "-";
    if (r.flops > 0) std::snprintf(gf, sizeof gf, "%.2f", r.flops / r.seconds * 1e-9);
    char plant_rate[32] = "-";
    if (r.m > 0) std::snprintf(plant_rate, sizeof plant_rate, "%.4g", rate * r.m);
    std::printf("%-46s %12.4f %16.4g %16s %10s\n", r.name.c_str(), 1e3 * r.seconds, rate, plant_rate, gf);
    out += r.name + "," + std::to_string(r.m) + "," + formats::FormatDouble(r.seconds) + "," + formats::FormatDouble(r.sample_steps) + "," +
           formats::FormatDouble(rate) + "," + formats::FormatDouble(rate * r.m) + "," + (r.flops > 0 ? formats::FormatDouble(r.flops / r.seconds * 1e-9) : "") + "\n";
  }
  if (!csv.empty()) formats::WriteFileAtomic(csv, out);
  return 0;
}

}  // namespace wcs::app

// wcs reproduce: one of the paper's experiments end to end: pre-training, training, evaluation on
// common random numbers against every baseline, example trajectories and the figures.

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/learner_flags.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/evaluate.h"
#include "wcs/studies/figures.h"
#include "wcs/studies/training.h"
#include "wcs/version.h"

namespace wcs::app {

namespace {

bool FileExists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

// The installed scenarios beside the running program (PREFIX/share/wcs/scenarios for
// PREFIX/bin/wcs), "" when the program's path is unknown.
std::string InstalledScenarioDir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  const std::string exe(buf, static_cast<std::size_t>(n));
  const std::size_t slash = exe.rfind('/');
  if (slash == std::string::npos) return "";
  return exe.substr(0, slash) + "/" WCS_SCENARIO_DIR_FROM_BINDIR;
}

// scenarios/NAME.yaml under the working directory, else among the installed scenarios of an
// installed wcs, else under the source tree wcs was built from.
std::string FindScenario(const std::string& name) {
  const std::string local = "scenarios/" + name + ".yaml";
  if (FileExists(local)) return local;
  const std::string dir = InstalledScenarioDir();
  if (!dir.empty() && FileExists(dir + "/" + name + ".yaml")) return dir + "/" + name + ".yaml";
  const std::string source = std::string(WCS_SCENARIO_DIR) + "/" + name + ".yaml";
  if (FileExists(source)) return source;
  throw InputError("reproduce: cannot find " + local + " (run from the repository root)");
}

}  // namespace

int RunReproduce(const Args& args) {
  po::options_description options("options");
  std::string experiment, out_dir;
  long long seed = -1, test_episodes = -1;
  LearnerFlags learner_flags;
  int threads = 2;
  options.add_options()
      ("experiment", po::value(&experiment)->required(), "paper-clean or paper-noisy")
      ("out", po::value(&out_dir), "output directory [default: runs/EXPERIMENT]")
      ("seed", po::value(&seed), "training seed [default: the scenario's seed]; evaluation uses the scenario's seed")
      ("test-episodes", po::value(&test_episodes), "test episodes [default: the scenario's test.episodes]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("force", "overwrite the results of an earlier run in --out")
      ("quiet", "no progress output");
  learner_flags.Add(options, /*training_shape=*/false);
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("experiment", 1);
  po::variables_map vm;
  if (!ParseCommandLine("reproduce", "paper-clean|paper-noisy [--out DIR] [--seed S] [--threads K] [--set KEY.PATH=VALUE ...]", args, options,
                        positional, vm))
    return 0;
  WCS_REQUIRE(experiment == "paper-clean" || experiment == "paper-noisy",
              "reproduce: expected paper-clean or paper-noisy, got '" << experiment << "'");
  learner_flags.Validate(vm);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(!vm.count("test-episodes") || (test_episodes > 0 && test_episodes <= 10000000), "--test-episodes must be in [1, 1e7]");
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  if (!vm.count("out")) out_dir = "runs/" + experiment;
  formats::CheckOutputDirectory(out_dir, {"train.csv", "policy.json", "eval.csv", "summary.json"}, vm.count("force") > 0);
  const bool quiet = vm.count("quiet") > 0;

  const std::string path = FindScenario(experiment);
  studies::TrainJob job;
  job.scenario = formats::LoadScenario(path, overrides);
  const std::uint64_t eval_seed = job.scenario.spec.seed;
  job.learner = learner_flags.Resolve(job.scenario, vm, /*paper_pretrain=*/experiment == "paper-noisy");
  job.learner.train.threads = threads;
  job.learner.train.seed = vm.count("seed") ? static_cast<std::uint64_t>(seed) : job.scenario.spec.seed;

  if (!quiet) std::fprintf(stderr, "reproduce %s: training (%d iterations)...\n", experiment.c_str(), job.learner.train.iterations);
  int last_percent = -1;
  const studies::TrainResult trained = studies::RunTrainJob(job, [&](const rl::IterationStats& s) {
    const int pct = static_cast<int>(100.0 * (s.iteration + 1) / std::max(1, job.learner.train.iterations));
    if (!quiet && pct / 10 != last_percent / 10) {
      std::fprintf(stderr, "  iteration %d  mean training cost %.6g\n", s.iteration + 1, s.mean_cost);
      last_percent = pct;
    }
  });
  studies::WriteTrainOutputs(out_dir, job, trained);
  const rl::System& system = *trained.system;

  // Evaluation on the scenario's seed (independent of the training streams).
  std::vector<std::unique_ptr<policy::AllocationPolicy>> baselines;
  std::vector<const policy::AllocationPolicy*> all = {trained.policy.get()};
  for (const auto& name : rl::BuiltinPolicyNames()) {
    baselines.push_back(rl::MakePolicy(name, system));
    all.push_back(baselines.back().get());
  }
  rl::SimulationOptions so;
  so.episodes = vm.count("test-episodes") ? static_cast<int>(test_episodes) : system.spec().test_episodes;
  so.horizon = system.spec().test_horizon;
  so.seed = eval_seed;
  so.threads = threads;
  so.record_trajectory = true;
  if (!quiet) std::fprintf(stderr, "reproduce %s: evaluating on %d test episodes...\n", experiment.c_str(), so.episodes);
  const rl::Evaluation ev = rl::EvaluatePolicies(system, all, so);
  const std::string json = formats::EvaluationJson(ev, "control-aware");
  formats::WriteFileAtomic(out_dir + "/eval.csv", formats::EvaluationCsv(ev));
  formats::WriteFileAtomic(out_dir + "/summary.json", "{\"wcs_version\": \"" WCS_VERSION "\", \"command\": \"reproduce\", \"experiment\": " +
                                                 formats::JsonString(experiment) + ", \"scenario_hash\": " + formats::JsonString(formats::ScenarioHash(system.spec())) +
                                                 ", \"training_seed\": " + std::to_string(job.learner.train.seed) +
                                                 ", \"evaluation_seed\": " + std::to_string(so.seed) + ", \"evaluation\": " + json + "}\n");

  // Figure data: trajectories, training curve, test comparison, policy slice.
  std::vector<std::string> plants, csvs, titles;
  for (const auto& pm : system.plants()) plants.push_back(pm.name);
  for (const auto& pe : ev.policies) {
    std::ostringstream os;
    const rl::Trajectory& tr = *pe.result.trajectory;
    os << "step,time";
    for (const auto& pm : system.plants()) os << "," << pm.name << ".x0," << pm.name << ".h," << pm.name << ".p," << pm.name << ".success";
    os << "\n";
    for (int k = 0; k < tr.p.cols(); ++k) {
      os << k << "," << formats::FormatDouble(k * system.spec().sample_period);
      for (int i = 0; i < system.m(); ++i)
        os << "," << formats::FormatDouble(tr.x(system.plants()[i].offset, k)) << "," << formats::FormatDouble(tr.h(i, k)) << ","
           << formats::FormatDouble(tr.p(i, k)) << "," << static_cast<int>(tr.success(i, k));
      os << "\n";
    }
    const std::string file = "trajectory-" + pe.name + ".csv";
    formats::WriteFileAtomic(out_dir + "/" + file, os.str());
    csvs.push_back(file);
    titles.push_back(pe.name);
  }
  {
    std::ostringstream os;
    const int window = std::max(1, static_cast<int>(trained.history.size()) / 20);
    os << "iteration,mean_cost,moving_average\n";
    double sum = 0.0;
    for (std::size_t i = 0; i < trained.history.size(); ++i) {
      sum += trained.history[i].mean_cost;
      if (i >= static_cast<std::size_t>(window)) sum -= trained.history[i - window].mean_cost;
      const double n = static_cast<double>(std::min<std::size_t>(i + 1, window));
      os << i << "," << formats::FormatDouble(trained.history[i].mean_cost) << "," << formats::FormatDouble(sum / n) << "\n";
    }
    formats::WriteFileAtomic(out_dir + "/training-curve.csv", os.str());
    std::ostringstream wide;
    wide << "episode";
    for (const auto& pe : ev.policies) wide << "," << pe.name;
    wide << "\n";
    for (int e = 0; e < so.episodes; ++e) {
      wide << e;
      for (const auto& pe : ev.policies) wide << "," << formats::FormatDouble(pe.result.cost[e]);
      wide << "\n";
    }
    formats::WriteFileAtomic(out_dir + "/eval-wide.csv", wide.str());
    // Power to plant 1 over its state and fading, the other plants at x = x*, h = 1/lambda.
    std::ostringstream slice;
    slice << "x,h,p\n";
    const int nx = 61, nh = 61;
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(system.state_dim(), nx * nh), H(system.m(), nx * nh), P(system.m(), nx * nh);
    for (int i = 0; i < system.m(); ++i) {
      X.block(system.plants()[i].offset, 0, system.plants()[i].n, nx * nh).colwise() = system.plants()[i].x_op;
      H.row(i).setConstant(1.0 / system.plants()[i].fading_rate);
    }
    for (int a = 0; a < nx; ++a)
      for (int b = 0; b < nh; ++b) {
        const int c = a * nh + b;
        X(0, c) = system.plants()[0].x_op[0] - 6.0 + 12.0 * a / (nx - 1);
        H(0, c) = 3.0 * b / (nh - 1);
      }
    trained.policy->Allocate(X, H, P);
    for (int a = 0; a < nx; ++a) {
      for (int b = 0; b < nh; ++b) {
        const int c = a * nh + b;
        slice << formats::FormatDouble(X(0, c)) << "," << formats::FormatDouble(H(0, c)) << "," << formats::FormatDouble(P(0, c)) << "\n";
      }
      slice << "\n";
    }
    formats::WriteFileAtomic(out_dir + "/slice.csv", slice.str());
  }
  if (studies::GnuplotAvailable()) {
    const std::string tag = experiment + " (" + std::to_string(system.m()) + " plants, p_{max} = " + formats::FormatDouble(system.spec().p_max) + ")";
    studies::RunGnuplot(out_dir, "fig-training", studies::TrainingCurveScript("training: " + tag, std::max(1, static_cast<int>(trained.history.size()) / 20)));
    studies::RunGnuplot(out_dir, "fig-episode", studies::EpisodeScript(csvs.front(), plants, 1, "learned policy, test episode 0: " + tag));
    studies::RunGnuplot(out_dir, "fig-states-by-policy", studies::StatesByPolicyScript(csvs, titles, plants));
    studies::RunGnuplot(out_dir, "fig-policy-slice", studies::PolicySliceScript("learned power to plant 1, other plants at x = 0, h = 1/lambda"));
    std::vector<std::string> names;
    for (const auto& pe : ev.policies) names.push_back(pe.name);
    studies::RunGnuplot(out_dir, "fig-test-comparison", studies::TestComparisonScript(names, std::min(so.episodes, 100), "test comparison: " + tag));
  } else {
    std::fprintf(stderr, "reproduce: gnuplot (pngcairo) not found, figures skipped; their data and scripts are in %s\n", out_dir.c_str());
  }

  std::printf("%s: trained %d iterations x %d episodes x %d steps (training seed %llu) in %.1f s\n", experiment.c_str(),
              job.learner.train.iterations, trained.episodes, trained.horizon,
              static_cast<unsigned long long>(job.learner.train.seed), trained.seconds);
  std::printf("test: %d episodes x %d steps, seed %llu, common random numbers\n", so.episodes, so.horizon,
              static_cast<unsigned long long>(so.seed));
  std::cout << formats::EvaluationTable(ev, "control-aware");
  std::printf("results and figures in %s\n", out_dir.c_str());
  return 0;
}

}  // namespace wcs::app

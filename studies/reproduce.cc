#include "wcs/studies/reproduce.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>

#include "formats/json.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/studies/figures.h"
#include "wcs/version.h"

namespace wcs::studies {

namespace {

bool FileExists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

// The folder of the running executable, "" when unknown.
std::string ExecutableDirectory() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  const std::string exe(buf, static_cast<std::size_t>(n));
  const std::size_t slash = exe.rfind('/');
  return slash == std::string::npos ? "" : exe.substr(0, slash);
}

// One row per step of test episode 0: step, time and per plant x0, h, p, success.
std::string ReproduceTrajectoryCsv(const rl::System& system, const rl::Trajectory& tr) {
  std::ostringstream os;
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
  return os.str();
}

std::string TrainingCurveCsv(const std::vector<rl::IterationStats>& history) {
  std::ostringstream os;
  const int window = std::max(1, static_cast<int>(history.size()) / 20);
  os << "iteration,mean_cost,moving_average\n";
  double sum = 0.0;
  for (std::size_t i = 0; i < history.size(); ++i) {
    sum += history[i].mean_cost;
    if (i >= static_cast<std::size_t>(window)) sum -= history[i - window].mean_cost;
    const double n = static_cast<double>(std::min<std::size_t>(i + 1, window));
    os << i << "," << formats::FormatDouble(history[i].mean_cost) << "," << formats::FormatDouble(sum / n) << "\n";
  }
  return os.str();
}

std::string EvalWideCsv(const rl::Evaluation& ev) {
  std::ostringstream wide;
  wide << "episode";
  for (const auto& pe : ev.policies) wide << "," << pe.name;
  wide << "\n";
  for (int e = 0; e < ev.options.episodes; ++e) {
    wide << e;
    for (const auto& pe : ev.policies) wide << "," << formats::FormatDouble(pe.result.cost[e]);
    wide << "\n";
  }
  return wide.str();
}

// Power to plant 1 over its state and fading, the other plants at x = x*, h = 1/lambda.
std::string SliceCsv(const rl::System& system, const policy::AllocationPolicy& policy) {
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
  policy.Allocate(X, H, P);
  for (int a = 0; a < nx; ++a) {
    for (int b = 0; b < nh; ++b) {
      const int c = a * nh + b;
      slice << formats::FormatDouble(X(0, c)) << "," << formats::FormatDouble(H(0, c)) << "," << formats::FormatDouble(P(0, c)) << "\n";
    }
    slice << "\n";
  }
  return slice.str();
}

}  // namespace

std::vector<std::string> ScenarioSearchPath() {
  std::vector<std::string> dirs = {"scenarios"};
  const std::string exe_dir = ExecutableDirectory();
  if (!exe_dir.empty()) dirs.push_back(exe_dir + "/../share/wcs/scenarios");
  dirs.push_back(WCS_SCENARIO_DIR);
  return dirs;
}

std::string FindScenario(const std::string& name) {
  for (const std::string& dir : ScenarioSearchPath()) {
    const std::string path = dir + "/" + name + ".yaml";
    if (FileExists(path)) return path;
  }
  throw InputError("reproduce: cannot find scenarios/" + name + ".yaml (run from the repository root)");
}

ReproduceResult Reproduce(const ReproduceOptions& options, const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  const TrainJob& job = options.job;
  const std::string& out_dir = options.out_dir;
  const std::uint64_t eval_seed = job.scenario.spec.seed;
  ReproduceResult r;

  say("reproduce " + options.experiment + ": training (" + std::to_string(job.learner.train.iterations) + " iterations)...");
  int last_percent = -1;
  r.trained = RunTrainJob(job, [&](const rl::IterationStats& s) {
    const int pct = static_cast<int>(100.0 * (s.iteration + 1) / std::max(1, job.learner.train.iterations));
    if (pct / 10 != last_percent / 10) {
      char line[128];
      std::snprintf(line, sizeof line, "  iteration %d  mean training cost %.6g", s.iteration + 1, s.mean_cost);
      say(line);
      last_percent = pct;
    }
  });
  WriteTrainOutputs(out_dir, job, r.trained);
  const rl::System& system = *r.trained.system;

  // Evaluation on the scenario's seed (independent of the training streams).
  std::vector<std::unique_ptr<policy::AllocationPolicy>> baselines;
  std::vector<const policy::AllocationPolicy*> all = {r.trained.policy.get()};
  for (const auto& name : rl::BuiltinPolicyNames()) {
    baselines.push_back(rl::MakePolicy(name, system));
    all.push_back(baselines.back().get());
  }
  rl::SimulationOptions so;
  so.episodes = options.test_episodes > 0 ? options.test_episodes : system.spec().test_episodes;
  so.horizon = system.spec().test_horizon;
  so.seed = eval_seed;
  so.threads = options.threads;
  so.record_trajectory = true;
  say("reproduce " + options.experiment + ": evaluating on " + std::to_string(so.episodes) + " test episodes...");
  r.evaluation = rl::EvaluatePolicies(system, all, so);
  const rl::Evaluation& ev = r.evaluation;
  formats::WriteFileAtomic(out_dir + "/eval.csv", formats::EvaluationCsv(ev));
  formats::Json summary;
  summary["wcs_version"] = WCS_VERSION;
  summary["command"] = "reproduce";
  summary["experiment"] = options.experiment;
  summary["scenario_hash"] = formats::ScenarioHash(system.spec());
  summary["training_seed"] = job.learner.train.seed;
  summary["evaluation_seed"] = so.seed;
  summary["evaluation"] = formats::Json::parse(formats::EvaluationJson(ev, "control-aware"));
  formats::WriteFileAtomic(out_dir + "/summary.json", summary.dump(1) + "\n");

  // Figure data: trajectories, training curve, test comparison, policy slice.
  std::vector<std::string> plants, csvs, titles;
  for (const auto& pm : system.plants()) plants.push_back(pm.name);
  for (const auto& pe : ev.policies) {
    const std::string file = "trajectory-" + pe.name + ".csv";
    formats::WriteFileAtomic(out_dir + "/" + file, ReproduceTrajectoryCsv(system, *pe.result.trajectory));
    csvs.push_back(file);
    titles.push_back(pe.name);
  }
  formats::WriteFileAtomic(out_dir + "/training-curve.csv", TrainingCurveCsv(r.trained.history));
  formats::WriteFileAtomic(out_dir + "/eval-wide.csv", EvalWideCsv(ev));
  formats::WriteFileAtomic(out_dir + "/slice.csv", SliceCsv(system, *r.trained.policy));
  if (GnuplotAvailable()) {
    const std::string tag = options.experiment + " (" + std::to_string(system.m()) + " plants, p_{max} = " +
                            formats::FormatDouble(system.spec().p_max) + ")";
    const int window = std::max(1, static_cast<int>(r.trained.history.size()) / 20);
    RunGnuplot(out_dir, "fig-training", TrainingCurveScript("training: " + tag, window));
    RunGnuplot(out_dir, "fig-episode", EpisodeScript(csvs.front(), plants, 1, "learned policy, test episode 0: " + tag));
    RunGnuplot(out_dir, "fig-states-by-policy", StatesByPolicyScript(csvs, titles, plants));
    RunGnuplot(out_dir, "fig-policy-slice", PolicySliceScript("learned power to plant 1, other plants at x = 0, h = 1/lambda"));
    RunGnuplot(out_dir, "fig-test-comparison", TestComparisonScript(titles, std::min(so.episodes, 100), "test comparison: " + tag));
    r.figures = true;
  }
  return r;
}

std::string ReproduceReport(const ReproduceOptions& options, const ReproduceResult& r) {
  const rl::SimulationOptions& so = r.evaluation.options;
  char line[512];
  std::string out;
  std::snprintf(line, sizeof line, "%s: trained %d iterations x %d episodes x %d steps (training seed %llu) in %.1f s\n",
                options.experiment.c_str(), options.job.learner.train.iterations, r.trained.episodes, r.trained.horizon,
                static_cast<unsigned long long>(options.job.learner.train.seed), r.trained.seconds);
  out += line;
  std::snprintf(line, sizeof line, "test: %d episodes x %d steps, seed %llu, common random numbers\n", so.episodes, so.horizon,
                static_cast<unsigned long long>(so.seed));
  out += line;
  out += formats::EvaluationTable(r.evaluation, "control-aware");
  out += "results and figures in " + options.out_dir + "\n";
  return out;
}

}  // namespace wcs::studies

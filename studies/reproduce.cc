#include "wcs/studies/reproduce.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "formats/json.h"
#include "wcs/common/check.h"
#include "wcs/common/simd.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/studies/figures.h"
#include "wcs/studies/report.h"
#include "wcs/studies/simulation.h"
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

// Power to plant 1 over its first state entry (x*_0 +- 6 sigma_0) and its fading ([0, 3/lambda_1]),
// the other plants at x = x*, h = 1/lambda. For the paper's plants (sigma_0 = lambda = 1) the grid
// is x*_0 - 6 + 12 a / 60, h = 3 b / 60.
std::string SliceCsv(const rl::System& system, const policy::AllocationPolicy& policy) {
  std::ostringstream slice;
  slice << "x,h,p\n";
  const int nx = 61, nh = 61;
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(system.state_dim(), nx * nh), H(system.m(), nx * nh), P(system.m(), nx * nh);
  for (int i = 0; i < system.m(); ++i) {
    X.block(system.plants()[i].offset, 0, system.plants()[i].n, nx * nh).colwise() = system.plants()[i].x_op;
    H.row(i).setConstant(1.0 / system.plants()[i].fading_rate);
  }
  double sigma = system.plants()[0].S0_factor.rows() > 0 ? system.plants()[0].S0_factor.row(0).norm() : 0.0;
  if (!(sigma > 0.0) || !std::isfinite(sigma)) sigma = 1.0;
  const double h_max = 3.0 / system.plants()[0].fading_rate;
  for (int a = 0; a < nx; ++a)
    for (int b = 0; b < nh; ++b) {
      const int c = a * nh + b;
      X(0, c) = system.plants()[0].x_op[0] - 6.0 * sigma + 12.0 * sigma * a / (nx - 1);
      H(0, c) = h_max * b / (nh - 1);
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
  throw InputError("reproduce: cannot find scenarios/" + name + ".yaml (expected a scenario file, or the name of a shipped "
                   "scenario such as paper-clean or paper-noisy run from the repository root)");
}

const std::vector<std::string> kReproduceFiles = {"train.csv", "policy.json", "eval.csv", "summary.json", "report.html"};

ReproduceTarget ResolveReproduceTarget(const std::string& arg) {
  auto ends_with = [&](const std::string& suffix) {
    return arg.size() >= suffix.size() && arg.compare(arg.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  ReproduceTarget t;
  struct stat st;
  const bool regular = ::stat(arg.c_str(), &st) == 0 && S_ISREG(st.st_mode);
  const bool file = regular || ends_with(".yaml") || ends_with(".yml") || arg.find('/') != std::string::npos;
  t.path = file ? arg : FindScenario(arg);
  std::string stem = t.path.substr(t.path.rfind('/') == std::string::npos ? 0 : t.path.rfind('/') + 1);
  for (const char* ext : {".yaml", ".yml"}) {
    const std::string e(ext);
    if (stem.size() > e.size() && stem.compare(stem.size() - e.size(), e.size(), e) == 0) {
      stem.resize(stem.size() - e.size());
      break;
    }
  }
  t.name = stem;
  return t;
}

ReproduceResult Reproduce(const ReproduceOptions& options, const std::function<void(const std::string&)>& progress,
                          const std::function<void(const rl::IterationStats&)>& iteration) {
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
    if (iteration) {
      iteration(s);
      return;
    }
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
  const auto t_eval = std::chrono::steady_clock::now();
  r.evaluation = rl::EvaluatePolicies(system, all, so, options.reference, options.statistics);
  r.evaluation_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_eval).count();
  const rl::Evaluation& ev = r.evaluation;
  formats::WriteFileAtomic(out_dir + "/eval.csv", formats::EvaluationCsv(ev));
  formats::Json summary;
  summary["wcs_version"] = WCS_VERSION;
  summary["simd_target"] = simd::ActiveName();  // the kernels' instruction set (wcs/common/simd.h)
  summary["command"] = "reproduce";
  summary["experiment"] = options.experiment;
  summary["scenario"] = system.spec().name;
  if (!options.scenario_file.empty()) summary["scenario_file"] = options.scenario_file;
  if (!options.command_line.empty()) summary["command_line"] = options.command_line;
  summary["scenario_hash"] = formats::ScenarioHash(system.spec());
  summary["training_seed"] = job.learner.train.seed;
  summary["evaluation_seed"] = so.seed;
  summary["evaluation"] = formats::Json::parse(formats::EvaluationJson(ev, "control-aware"));
  formats::WriteFileAtomic(out_dir + "/summary.json", summary.dump(1) + "\n");

  // Figure data: trajectories, training curve, test comparison, policy slice.
  std::vector<std::string> plants, state_columns, titles;
  for (const auto& pm : system.plants()) {
    plants.push_back(pm.name);
    state_columns.push_back(formats::TrajectoryStateColumns(pm).front());
  }
  const std::vector<std::string> csvs = WriteTrajectories(out_dir, system, ev);
  for (const auto& pe : ev.policies) titles.push_back(pe.name);
  formats::WriteFileAtomic(out_dir + "/training-curve.csv", TrainingCurveCsv(r.trained.history));
  formats::WriteFileAtomic(out_dir + "/eval-wide.csv", EvalWideCsv(ev));
  formats::WriteFileAtomic(out_dir + "/slice.csv", SliceCsv(system, *r.trained.policy));
  std::vector<std::string> drawn;
  if (options.figures && GnuplotAvailable()) {
    say("reproduce " + options.experiment + ": drawing the figures...");
    const std::string tag = options.experiment + " (" + std::to_string(system.m()) + " plants, p_{max} = " +
                            formats::FormatDouble(system.spec().p_max) + ")";
    const int window = std::max(1, static_cast<int>(r.trained.history.size()) / 20);
    GnuplotBatch batch(out_dir);  // one gnuplot for the five figures
    auto draw = [&](const std::string& name, const std::string& script) { batch.Add(name, script); };
    draw("fig-training", TrainingCurveScript("training: " + tag, window));
    draw("fig-episode", EpisodeScript(csvs.front(), plants, state_columns, so.first_episode,
                                      "learned policy, test episode " + std::to_string(so.first_episode) + ": " + tag));
    draw("fig-states-by-policy", StatesByPolicyScript(csvs, titles, plants, state_columns, so.first_episode));
    draw("fig-policy-slice", PolicySliceScript("learned power to " + plants.front() + ", other plants at x = x*, h = 1/lambda"));
    draw("fig-test-comparison", TestComparisonScript(titles, std::min(so.episodes, 100), "test comparison: " + tag));
    drawn = batch.Draw();
    r.figures = true;
  }
  RunInfo info;
  info.command = "reproduce";
  info.command_line = options.command_line;
  info.seconds = r.evaluation_seconds;
  ReportExtras extras;
  extras.figures = drawn;
  char training[256];
  std::snprintf(training, sizeof training, "%d iterations x %d episodes x %d steps, seed %llu, %d pre-training iterations, %.1f s",
                job.learner.train.iterations, r.trained.episodes, r.trained.horizon,
                static_cast<unsigned long long>(job.learner.train.seed), job.learner.train.pretrain_iterations, r.trained.seconds);
  extras.details.push_back({"training", training});
  WriteRunReport(out_dir, system, ev, info, options.figures, {}, extras);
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

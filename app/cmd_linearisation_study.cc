// wcs linearisation-study: when does the linear model lie? The nonlinear and the linearised closed
// loops of a scenario on common random numbers over initial-state amplitudes and process-noise
// scales, and the learning cross-check (a policy trained on each model, both evaluated on the
// nonlinear plant). docs/linearisation-study.md.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/learner_flags.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/studies/figures.h"
#include "wcs/studies/linearisation_study.h"
#include "wcs/studies/training.h"
#include "wcs/version.h"

namespace wcs::app {

namespace {

std::vector<double> ParseNumbers(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && item[used] == ' ') ++used;
    WCS_REQUIRE(used > 0 && used == item.size() && std::isfinite(v),
                flag << ": expected a comma-separated list of numbers, got '" << item << "' in '" << text << "'");
    out.push_back(v);
  }
  WCS_REQUIRE(!out.empty(), flag << ": expected a comma-separated list of numbers, got '" << text << "'");
  return out;
}

struct CrossCheckRow {
  double amplitude = 0.0;
  std::string policy;
  rl::CostSummary summary;
  studies::PairedGap to_heuristic, to_trained_nonlinear;
  double left = 0.0;
};

std::string CrossCheckCsv(const std::vector<CrossCheckRow>& rows) {
  std::ostringstream os;
  os << "amplitude,policy,episodes,diverged,mean,std_error,median,gap_to_control_aware,gap_to_control_aware_se,"
        "gap_to_trained_nonlinear,gap_to_trained_nonlinear_se,left_region\n";
  for (const CrossCheckRow& r : rows)
    os << formats::FormatDouble(r.amplitude) << "," << r.policy << "," << r.summary.episodes << "," << r.summary.diverged << ","
       << formats::FormatDouble(r.summary.mean) << "," << formats::FormatDouble(r.summary.std_error) << "," << formats::FormatDouble(r.summary.median)
       << "," << formats::FormatDouble(r.to_heuristic.gap) << "," << formats::FormatDouble(r.to_heuristic.std_error) << ","
       << formats::FormatDouble(r.to_trained_nonlinear.gap) << "," << formats::FormatDouble(r.to_trained_nonlinear.std_error) << ","
       << formats::FormatDouble(r.left) << "\n";
  return os.str();
}

std::string JsonNumbers(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + formats::FormatDouble(v[i]);
  return s + "]";
}

// The local order log(e_k / e_{k-1}) / log(a_k / a_{k-1}) between consecutive amplitudes (sorted)
// of one noise scale, and the least-squares slope over all of them.
void PrintOrders(const std::vector<studies::StudyPoint>& points, double scale, std::ostream& os) {
  std::vector<double> a, e;
  for (const studies::StudyPoint& p : points)
    if (p.noise_scale == scale) {
      a.push_back(p.amplitude);
      e.push_back(p.rms_error);
    }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", studies::LogLogSlope(a, e, 0.0, INFINITY));
  os << "noise scale " << formats::FormatDouble(scale) << ": least-squares slope of log(RMS error) on log(amplitude) = " << buf << "\n";
}

}  // namespace

int RunLinearisationStudy(const Args& args) {
  po::options_description options("options");
  std::string scenario_path, out_dir, amplitudes_arg, noise_arg = "1", policy_name, policy_file, allocation = "own",
                                                    validity_arg, train_amplitudes_arg;
  long long episodes = -1, horizon = -1, seed = -1, train_episodes = -1, train_horizon = -1;
  int threads = 1;
  LearnerFlags learner_flags;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML) with nonlinear plants, in any dynamics mode")
      ("amplitudes", po::value(&amplitudes_arg)->required(),
       "initial-state amplitudes a1,a2,...: x0 = x* + (a / sigma_ref) L z, so the largest initial standard deviation is a")
      ("noise-scale", po::value(&noise_arg)->default_value(noise_arg),
       "process-noise scales s1,s2,...: w ~ N(0, s^2 W) (0: no process noise)")
      ("policy", po::value(&policy_name), ("allocation policy of both loops [default: control-aware]: " + PolicyNamesHelp()).c_str())
      ("policy-file", po::value(&policy_file), "or a learned policy (policy.json of wcs train)")
      ("allow-other-scenario", "accept a policy file trained on another scenario of the same shape")
      ("allocation", po::value(&allocation)->default_value(allocation),
       "own: each loop's policy sees its own state; shared: the linearised loop gets the nonlinear loop's allocation")
      ("validity", po::value(&validity_arg),
       "validity region [PLANT.]xJ:BOUND,... (|x_j - x*_j| <= BOUND), or none [default: pendulum angle x0 and cart-pole "
       "angle x2 within pi/2]")
      ("episodes", po::value(&episodes), "episodes per point [default: the scenario's test.episodes]")
      ("horizon", po::value(&horizon), "steps per episode T [default: the scenario's test.horizon]")
      ("seed", po::value(&seed), "random seed [default: the scenario's seed]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("out", po::value(&out_dir)->required(), "write study.csv, crosscheck.csv, summary.json, scenario.yaml and the figure here")
      ("force", "overwrite the results of an earlier run in --out")
      ("no-crosscheck", "skip the learning cross-check (no training)")
      ("train-episodes", po::value(&train_episodes), "cross-check: episodes per training iteration [default: learner.episodes, else train.episodes]")
      ("train-horizon", po::value(&train_horizon), "cross-check: training horizon [default: learner.horizon]")
      ("train-amplitudes", po::value(&train_amplitudes_arg),
       "cross-check: training x0 amplitudes LO,HI, log-uniform [default: the smallest and largest of --amplitudes]")
      ("quiet", "no progress output");
  learner_flags.Add(options, /*training_shape=*/false);
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("linearisation-study",
                        "SCENARIO --amplitudes A1,A2,... --out DIR [--noise-scale S1,...] [--policy P | --policy-file F] "
                        "[--validity SPEC] [--set KEY=VALUE] [--episodes N] [--horizon T] [--seed S] [--threads K] [--iterations N] [--no-crosscheck]",
                        args, options, positional, vm))
    return 0;

  // Every flag is checked before any work or output.
  const bool quiet = vm.count("quiet") > 0, crosscheck = vm.count("no-crosscheck") == 0;
  // LearnerFlags reads --episodes and --horizon as training flags when present; here they are the
  // study's, so it sees the variables without them (--train-episodes/--train-horizon set those).
  po::variables_map learner_vm = vm;
  learner_vm.erase("episodes");
  learner_vm.erase("horizon");
  learner_flags.Validate(learner_vm);
  studies::StudyOptions so;
  so.amplitudes = ParseNumbers("--amplitudes", amplitudes_arg);
  so.noise_scales = ParseNumbers("--noise-scale", noise_arg);
  WCS_REQUIRE(!vm.count("episodes") || (episodes > 0 && episodes <= 100000000), "--episodes must be in [1, 1e8], got " << episodes);
  WCS_REQUIRE(!vm.count("horizon") || (horizon > 0 && horizon <= 10000000), "--horizon must be in [1, 1e7], got " << horizon);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(!vm.count("train-episodes") || (train_episodes > 0 && train_episodes <= 10000000),
              "--train-episodes must be in [1, 1e7], got " << train_episodes);
  WCS_REQUIRE(!vm.count("train-horizon") || (train_horizon > 0 && train_horizon <= 1000000),
              "--train-horizon must be in [1, 1e6], got " << train_horizon);
  WCS_REQUIRE(allocation == "own" || allocation == "shared", "--allocation: expected own or shared, got '" << allocation << "'");
  WCS_REQUIRE(!(vm.count("policy") && vm.count("policy-file")), "--policy and --policy-file: give one of them, not both");
  so.allocation = allocation == "own" ? studies::AllocationCoupling::kOwn : studies::AllocationCoupling::kShared;
  so.threads = threads;
  std::vector<double> train_amplitudes;
  if (vm.count("train-amplitudes")) {
    train_amplitudes = ParseNumbers("--train-amplitudes", train_amplitudes_arg);
    WCS_REQUIRE(train_amplitudes.size() == 2 && train_amplitudes[0] > 0 && train_amplitudes[1] >= train_amplitudes[0],
                "--train-amplitudes: expected LO,HI with 0 < LO <= HI, got '" << train_amplitudes_arg << "'");
  }

  formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  if (vm.count("seed")) scenario.spec.seed = static_cast<std::uint64_t>(seed);
  // The nonlinear variant through BuildSystem, so that a plant's error names its line.
  formats::LoadedScenario nonlinear = scenario;
  nonlinear.spec = studies::StudyVariant(scenario.spec, rl::Dynamics::kNonlinear, 1.0);
  const rl::System system = formats::BuildSystem(nonlinear);
  bool any_nonlinear = false;
  for (const rl::PlantModel& pm : system.plants()) any_nonlinear = any_nonlinear || !pm.plant->is_linear();
  WCS_REQUIRE(any_nonlinear, scenario_path << ": plants: every plant is linear, so its linearisation is exact; the study "
                                              "needs at least one nonlinear plant (pendulum, cartpole, expression)");
  const double sigma_ref = studies::InitialScaleReference(system);
  so.episodes = vm.count("episodes") ? static_cast<int>(episodes) : system.spec().test_episodes;
  so.horizon = vm.count("horizon") ? static_cast<int>(horizon) : system.spec().test_horizon;
  so.seed = system.spec().seed;
  so.Validate();

  std::unique_ptr<policy::AllocationPolicy> study_policy;
  std::string policy_label;
  if (vm.count("policy-file")) {
    formats::PolicyFileInfo info;
    auto learned = formats::LoadPolicy(policy_file, system, /*allow_other_scenario=*/true, &info);
    const std::string h_nl = formats::ScenarioHash(system.spec());
    const std::string h_lin = formats::ScenarioHash(studies::StudyVariant(system.spec(), rl::Dynamics::kLinearised, 1.0));
    WCS_REQUIRE(vm.count("allow-other-scenario") || info.scenario_hash == h_nl || info.scenario_hash == h_lin,
                policy_file << ": scenario_hash: the policy was trained on scenario '" << info.scenario_name << "' ("
                            << info.scenario_hash << "), not on this one in nonlinear (" << h_nl << ") or linearised ("
                            << h_lin << ") mode; pass --allow-other-scenario to use it anyway");
    study_policy = std::move(learned);
    policy_label = policy_file;
  } else {
    policy_label = vm.count("policy") ? policy_name : "control-aware";
    study_policy = rl::MakePolicy(policy_label, system);
  }
  studies::ValidityRegion region;
  if (!vm.count("validity")) region = studies::DefaultValidityRegion(system);
  else if (validity_arg != "none") region = studies::ParseValidityRegion("--validity", validity_arg, system);

  studies::TrainJob job_lin, job_nl;
  if (crosscheck) {
    rl::LearnerSpec learner = learner_flags.Resolve(scenario, learner_vm, /*paper_pretrain=*/true);
    learner.train.threads = threads;
    learner.train.seed = system.spec().seed;
    if (vm.count("train-episodes")) learner.train.episodes = static_cast<int>(train_episodes);
    if (vm.count("train-horizon")) {
      learner.train.horizon = static_cast<int>(train_horizon);
      learner.horizon_is_test = false;
    }
    const double lo = train_amplitudes.empty() ? *std::min_element(so.amplitudes.begin(), so.amplitudes.end()) : train_amplitudes[0];
    const double hi = train_amplitudes.empty() ? *std::max_element(so.amplitudes.begin(), so.amplitudes.end()) : train_amplitudes[1];
    learner.train.initial_scale_min = lo / sigma_ref;
    learner.train.initial_scale_max = hi / sigma_ref;
    learner.train.Validate();
    job_nl.scenario = nonlinear;
    job_nl.learner = learner;
    job_lin.scenario = scenario;
    job_lin.scenario.spec = studies::StudyVariant(scenario.spec, rl::Dynamics::kLinearised, 1.0);
    job_lin.learner = learner;
  }
  formats::CheckOutputDirectory(out_dir, {"study.csv", "crosscheck.csv", "summary.json", "fig-linearisation.png"}, vm.count("force") > 0);

  // The study.
  const int n_points = static_cast<int>(so.amplitudes.size() * so.noise_scales.size());
  if (!quiet)
    std::fprintf(stderr, "linearisation-study: %d points x %d episodes x %d steps, nonlinear (CVODE) and linearised\n",
                 n_points, so.episodes, so.horizon);
  std::vector<studies::StudyPoint> points;
  for (double s : so.noise_scales) {
    studies::StudyOptions one = so;
    one.noise_scales = {s};
    for (double a : so.amplitudes) {
      one.amplitudes = {a};
      points.push_back(studies::StudyLinearisationError(system.spec(), *study_policy, region, one).front());
      if (!quiet)
        std::fprintf(stderr, "  point %zu/%d: amplitude %g, noise scale %g: RMS error %.3g, relative cost gap %.3g\n",
                     points.size(), n_points, a, s, points.back().rms_error, points.back().relative_gap);
    }
  }

  // The cross-check: a policy trained on each model, both evaluated on the nonlinear plant.
  std::vector<CrossCheckRow> rows;
  studies::TrainResult trained_lin, trained_nl;
  if (crosscheck) {
    auto progress = [&](const char* what, int total) {
      return [what, total, quiet](const rl::IterationStats& s) {
        const int done = s.iteration + 1, every = std::max(1, total / 10);
        if (!quiet && (done % every == 0 || done == total))
          std::fprintf(stderr, "  training on the %s model: iteration %d/%d, mean cost %.4g\n", what, done, total, s.mean_cost);
      };
    };
    const int iterations = job_lin.learner.train.iterations;
    trained_lin = studies::RunTrainJob(job_lin, progress("linearised", iterations));
    trained_nl = studies::RunTrainJob(job_nl, progress("nonlinear", iterations));
    const auto heuristic = rl::MakePolicy("control-aware", system);
    const std::vector<std::pair<std::string, const policy::AllocationPolicy*>> policies = {
        {"trained-linearised", trained_lin.policy.get()},
        {"trained-nonlinear", trained_nl.policy.get()},
        {"control-aware", heuristic.get()}};
    for (double a : so.amplitudes) {
      std::vector<studies::AmplitudeEvaluation> evs;
      for (const auto& [name, pol] : policies) evs.push_back(studies::EvaluateAtAmplitude(system, *pol, region, a, so));
      for (std::size_t j = 0; j < policies.size(); ++j) {
        CrossCheckRow row;
        row.amplitude = a;
        row.policy = policies[j].first;
        row.summary = rl::Summarise(evs[j].cost, evs[j].diverged);
        auto paired = [&](const studies::AmplitudeEvaluation& ref) {
          std::vector<unsigned char> excl(so.episodes);
          for (int e = 0; e < so.episodes; ++e)
            excl[e] = evs[j].diverged[e] || ref.diverged[e] || !std::isfinite(evs[j].cost[e]) || !std::isfinite(ref.cost[e]);
          return studies::RelativeGap(evs[j].cost, ref.cost, excl);
        };
        row.to_heuristic = paired(evs[2]);
        row.to_trained_nonlinear = paired(evs[1]);
        long long left = 0;
        for (unsigned char f : evs[j].left) left += f;
        row.left = region.empty() ? NAN : static_cast<double>(left) / so.episodes;
        rows.push_back(row);
      }
      if (!quiet) std::fprintf(stderr, "  cross-check evaluated at amplitude %g\n", a);
    }
  }

  // Outputs, only now that everything succeeded.
  std::ostringstream summary;
  summary << "{\"wcs_version\": " << formats::JsonString(WCS_VERSION) << ", \"command\": \"linearisation-study\", \"scenario\": "
          << formats::JsonString(system.spec().name) << ", \"scenario_file\": " << formats::JsonString(scenario_path) << ", \"overrides\": [";
  for (std::size_t k = 0; k < overrides.size(); ++k) summary << (k ? ", " : "") << formats::JsonString(overrides[k]);
  summary << "]"
          << ", \"seed\": " << so.seed << ", \"episodes\": " << so.episodes << ", \"horizon\": " << so.horizon
          << ", \"amplitudes\": " << JsonNumbers(so.amplitudes) << ", \"noise_scales\": " << JsonNumbers(so.noise_scales)
          << ", \"sigma_ref\": " << formats::FormatDouble(sigma_ref) << ", \"policy\": " << formats::JsonString(policy_label)
          << ", \"allocation\": " << formats::JsonString(ToString(so.allocation)) << ", \"validity\": " << formats::JsonString(region.text)
          << ", \"slopes\": {";
  for (std::size_t j = 0; j < so.noise_scales.size(); ++j) {
    std::vector<double> a, rms, mx, gap;
    for (const studies::StudyPoint& p : points)
      if (p.noise_scale == so.noise_scales[j]) {
        a.push_back(p.amplitude);
        rms.push_back(p.rms_error);
        mx.push_back(p.max_error);
        gap.push_back(std::abs(p.relative_gap));
      }
    summary << (j ? ", " : "") << formats::JsonString(formats::FormatDouble(so.noise_scales[j])) << ": {\"rms_error\": "
            << formats::JsonNumber(studies::LogLogSlope(a, rms, 0.0, INFINITY)) << ", \"max_error\": " << formats::JsonNumber(studies::LogLogSlope(a, mx, 0.0, INFINITY))
            << ", \"abs_relative_gap\": " << formats::JsonNumber(studies::LogLogSlope(a, gap, 0.0, INFINITY)) << "}";
  }
  summary << "}";
  if (crosscheck) {
    summary << ", \"crosscheck\": {\"iterations\": " << job_lin.learner.train.iterations << ", \"episodes\": " << trained_lin.episodes
            << ", \"horizon\": " << trained_lin.horizon << ", \"train_amplitudes\": "
            << JsonNumbers({job_lin.learner.train.initial_scale_min * sigma_ref, job_lin.learner.train.initial_scale_max * sigma_ref})
            << ", \"final_mean_cost\": {\"linearised\": "
            << formats::JsonNumber(trained_lin.history.empty() ? NAN : trained_lin.history.back().mean_cost) << ", \"nonlinear\": "
            << formats::JsonNumber(trained_nl.history.empty() ? NAN : trained_nl.history.back().mean_cost) << "}}";
  }
  summary << ", \"resolved_scenario\": " << formats::JsonString(formats::ResolvedScenarioYaml(system.spec())) << "}\n";

  formats::EnsureDirectory(out_dir);
  formats::WriteFileAtomic(out_dir + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  formats::WriteFileAtomic(out_dir + "/study.csv", studies::StudyCsv(points));
  if (crosscheck) {
    formats::WriteFileAtomic(out_dir + "/crosscheck.csv", CrossCheckCsv(rows));
    studies::WriteTrainOutputs(out_dir + "/train-linearised", job_lin, trained_lin);
    studies::WriteTrainOutputs(out_dir + "/train-nonlinear", job_nl, trained_nl);
  }
  formats::WriteFileAtomic(out_dir + "/fig-linearisation.csv", studies::StudyFigureData(points));
  formats::WriteFileAtomic(out_dir + "/summary.json", summary.str());
  bool figure = false;
  if (studies::GnuplotAvailable()) {
    studies::RunGnuplot(out_dir, "fig-linearisation",
               studies::StudyFigureScript(points, system.spec().name + ": nonlinear vs linearised closed loops, policy " + policy_label +
                                             ", allocation " + ToString(so.allocation)));
    figure = true;
  } else {
    std::fprintf(stderr, "linearisation-study: gnuplot (pngcairo) not found, figure skipped; its data is in %s\n", out_dir.c_str());
  }

  // The terminal report.
  std::printf("scenario %s: %d plants, %d episodes x %d steps per point, seed %llu, policy %s, allocation %s\n",
              system.spec().name.c_str(), system.m(), so.episodes, so.horizon, static_cast<unsigned long long>(so.seed),
              policy_label.c_str(), ToString(so.allocation));
  std::printf("x0 = x* + (a / %g) L z (largest initial std = a); validity region: %s\n", sigma_ref,
              region.empty() ? "none" : region.text.c_str());
  std::printf("%9s %6s %11s %11s %12s %10s %12s %10s %9s %8s %8s\n", "amplitude", "noise", "rms error", "max error",
              "J nonlinear", "(se)", "J linearised", "(se)", "rel. gap", "left nl", "left lin");
  for (const studies::StudyPoint& p : points)
    std::printf("%9.4g %6.3g %11.3e %11.3e %12.5g %10.3g %12.5g %10.3g %9.3g %8.3f %8.3f\n", p.amplitude, p.noise_scale,
                p.rms_error, p.max_error, p.cost_nonlinear.mean, p.cost_nonlinear.std_error, p.cost_linearised.mean,
                p.cost_linearised.std_error, p.relative_gap, p.left_nonlinear, p.left_linearised);
  for (double s : so.noise_scales) PrintOrders(points, s, std::cout);
  if (crosscheck) {
    std::printf("cross-check on the nonlinear plant (trained %d iterations x %d episodes x %d steps on each model):\n",
                job_lin.learner.train.iterations, trained_lin.episodes, trained_lin.horizon);
    std::printf("%9s %-20s %12s %10s %16s %18s %8s\n", "amplitude", "policy", "mean cost", "(se)", "vs control-aware",
                "vs trained-nonlin.", "left");
    for (const CrossCheckRow& r : rows)
      std::printf("%9.4g %-20s %12.5g %10.3g %+9.3f (%.3f) %+11.3f (%.3f) %8.3f\n", r.amplitude, r.policy.c_str(), r.summary.mean,
                  r.summary.std_error, r.to_heuristic.gap, r.to_heuristic.std_error, r.to_trained_nonlinear.gap,
                  r.to_trained_nonlinear.std_error, r.left);
  }
  std::printf("results written to %s%s\n", out_dir.c_str(), figure ? " (figure fig-linearisation.png)" : "");
  return 0;
}

}  // namespace wcs::app

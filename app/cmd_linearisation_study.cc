// wcs linearisation-study: when does the linear model lie? The nonlinear and the linearised closed
// loops of a scenario on common random numbers over initial-state amplitudes and process-noise
// scales, and the learning cross-check (a policy trained on each model, both evaluated on the
// nonlinear plant). docs/linearisation-study.md.

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/learner_flags.h"
#include "app/progress.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/studies/linearisation_run.h"
#include "wcs/studies/linearisation_study.h"
#include "wcs/studies/training.h"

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

}  // namespace

// Long (about 150 lines) because it is the command's whole flag list and the check of every flag
// before any work, one short block per flag; the study itself is studies::RunLinearisationStudy.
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
      ("out", po::value(&out_dir)->required(), "write study.csv, crosscheck.csv, summary.json, scenario.yaml, the figure and report.html here")
      ("force", "overwrite the results of an earlier run in --out")
      ("crosscheck", "also run the learning cross-check: two trainings (minutes; the expected time is printed), written after the study's results")
      ("no-crosscheck", "no learning cross-check (the default since 0.2.0; kept for old command lines)")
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
                        "[--validity SPEC] [--set KEY=VALUE] [--episodes N] [--horizon T] [--seed S] [--threads K] [--crosscheck [--iterations N ...]]",
                        args, options, positional, vm))
    return 0;

  // Every flag is checked before any work or output.
  WCS_REQUIRE(!(vm.count("crosscheck") && vm.count("no-crosscheck")), "--crosscheck and --no-crosscheck: give one of them");
  const bool quiet = vm.count("quiet") > 0, crosscheck = vm.count("crosscheck") > 0;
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

  studies::LinearisationStudyConfig config;
  studies::TrainJob& job_lin = config.train_linearised;
  studies::TrainJob& job_nl = config.train_nonlinear;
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
  formats::CheckOutputDirectory(out_dir, {"study.csv", "crosscheck.csv", "summary.json", "fig-linearisation.png", "report.html"}, vm.count("force") > 0);
  // Locked for the run; written into a staging folder beside --out and put in place in one step
  // (docs/reliability.md), once for the study and once more with the cross-check.
  formats::OutputDirectory out(out_dir, /*staged=*/true);
  // An earlier run's cross-check is not part of this run's result.
  const auto drop_crosscheck = [&] {
    std::error_code ec;
    for (const char* f : {"crosscheck.csv", "train-linearised", "train-nonlinear"}) std::filesystem::remove_all(out.path() + "/" + f, ec);
  };
  drop_crosscheck();

  config.system = &system;
  config.policy = study_policy.get();
  config.policy_label = policy_label;
  config.scenario_file = scenario_path;
  config.overrides = overrides;
  config.region = region;
  config.options = so;
  config.sigma_ref = sigma_ref;
  config.crosscheck = crosscheck;

  // On a terminal one line redrawn: the study's points, then each cross-check training; the
  // cross-check's expected duration is printed whatever stderr is (unless --quiet).
  ProgressLine bar("linearisation-study: points", 0, ShowProgress(quiet));
  std::string phase = "linearisation-study: points";
  const auto progress = [&](const std::string& line) {
    int done = 0, total = 0;
    char model[32] = {0};
    if (std::sscanf(line.c_str(), "  point %d/%d", &done, &total) == 2) {
      bar.SetTotal(total);
      bar.Update(done, line.substr(line.find(':') + 2));
    } else if (std::sscanf(line.c_str(), "  training on the %31s model: iteration %d/%d", model, &done, &total) == 3) {
      const std::string label = std::string("linearisation-study: training on the ") + model + " model";
      if (label != phase) bar.Restart(label, total);
      phase = label;
      bar.Update(done, line.substr(line.find(", ") + 2));
    } else if (line.rfind("cross-check: ", 0) == 0 && !quiet && !bar.enabled()) {
      std::fprintf(stderr, "%s\n", line.c_str());
    } else {
      bar.Message(line);
    }
  };
  // The study first, written as soon as it is done, so that stopping the cross-check keeps it;
  // then the cross-check, and everything rewritten with it.
  studies::LinearisationStudyConfig study_only = config;
  study_only.crosscheck = false;
  const auto t0 = std::chrono::steady_clock::now();
  studies::LinearisationStudyResult result = studies::RunLinearisationStudy(study_only, progress);
  const double study_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  studies::WriteLinearisationStudy(out.path(), study_only, &result);
  const std::string command_line = CommandLine("linearisation-study", args);
  studies::WriteLinearisationReport(out.path(), out_dir, study_only, result, command_line, {study_seconds});
  out.Commit();
  if (crosscheck) {
    progress("linearisation-study: study results written to " + out_dir);
    const auto t1 = std::chrono::steady_clock::now();
    studies::RunCrossCheck(config, study_seconds, &result, progress);
    const double crosscheck_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    out.Stage();
    drop_crosscheck();
    studies::WriteLinearisationStudy(out.path(), config, &result);
    studies::WriteLinearisationReport(out.path(), out_dir, config, result, command_line, {study_seconds, crosscheck_seconds});
    out.Commit();
  }
  bar.Finish();
  if (!result.figure)
    std::fprintf(stderr, "linearisation-study: gnuplot (pngcairo) not found, figure skipped; its data is in %s\n", out_dir.c_str());
  std::cout << studies::LinearisationStudyReport(out_dir, config, result);
  return 0;
}

}  // namespace wcs::app

// wcs train: learn an allocation policy with REINFORCE on a scenario.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/learner_flags.h"
#include "app/progress.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/studies/report.h"
#include "wcs/studies/training.h"

namespace wcs::app {

namespace {

// Progress on stderr, on a terminal only (ProgressLine): iterations done of the total, elapsed
// time and ETA from the iterations' own times (so that pre-training does not distort the rate), the
// mean training cost.
class Progress {
 public:
  Progress(int total, bool quiet) : line_("train", total, ShowProgress(quiet)) {}
  void Update(const rl::IterationStats& s) {
    if (!line_.enabled()) return;
    if (!started_) line_.Restart("train", line_.total(), s.iteration);  // the clock starts at the first iteration (of a resumed run too)
    started_ = true;
    char extra[96];
    std::snprintf(extra, sizeof extra, "cost %.4g  grad norm %.3g", s.mean_cost, s.grad_norm);
    line_.Update(s.iteration + 1, extra);
  }
  void Finish() { line_.Finish(); }

 private:
  ProgressLine line_;
  bool started_ = false;
};

// Set by SIGINT/SIGTERM; the training loop polls it after every iteration, checkpoints and stops.
volatile std::sig_atomic_t g_stop_signal = 0;

void OnStopSignal(int sig) { g_stop_signal = sig; }

// Installs the handlers for the lifetime of the object and restores the previous ones after.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = OnStopSignal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// Files of a training run: --out refuses a directory holding any of them unless --force.
const std::vector<std::string> kRunFiles = {"checkpoint.json", "train.csv", "policy.json", "train-summary.json"};

}  // namespace

int RunTrain(const Args& args) {
  po::options_description options("options");
  std::string scenario_path, out_dir, resume_dir;
  long long seed = -1, checkpoint_every = 50, max_bad_steps = 20;
  LearnerFlags learner_flags;
  int threads = 1;
  options.add_options()
      ("scenario", po::value(&scenario_path), "scenario file (YAML); its learner: section sets the options [with --resume: DIR/scenario.yaml]")
      ("out", po::value(&out_dir), "output directory: train.csv, timing.csv, policy.json, scenario.yaml, train-summary.json, fig-learning-curve.png, report.html")
      ("seed", po::value(&seed), "training seed [default: the scenario's seed]")
      ("threads", po::value(&threads)->default_value(threads), "worker threads (results do not depend on it)")
      ("checkpoint-every", po::value(&checkpoint_every)->default_value(checkpoint_every),
       "write the checkpoint (PARENT/.DIR.resume/checkpoint.json, beside --out) every K iterations (0: only on SIGINT/SIGTERM)")
      ("resume", po::value(&resume_dir), "continue the interrupted run into DIR from its checkpoint (same scenario and flags)")
      ("force", "overwrite the results of an earlier run in --out")
      ("max-bad-steps", po::value(&max_bad_steps)->default_value(max_bad_steps),
       "stop after N consecutive skipped updates (non-finite gradient or every episode diverged); 0: never")
      ("no-figures", "write report.html without the learning-curve figure (no gnuplot run)")
      ("quiet", "no progress output");
  learner_flags.Add(options, /*training_shape=*/true);
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("train", "SCENARIO --out DIR [--iterations N] [--seed S] [--threads K] [--set KEY.PATH=VALUE ...]\n"
                        "       wcs train --resume DIR [SCENARIO and the same flags]", args, options, positional, vm))
    return 0;
  learner_flags.Validate(vm);
  WCS_REQUIRE(!vm.count("seed") || seed >= 0, "--seed must be >= 0, got " << seed);
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  WCS_REQUIRE(checkpoint_every >= 0 && checkpoint_every <= 10000000, "--checkpoint-every must be in [0, 1e7], got " << checkpoint_every);
  WCS_REQUIRE(max_bad_steps >= 0 && max_bad_steps <= 10000000, "--max-bad-steps must be in [0, 1e7], got " << max_bad_steps);
  const bool resume = vm.count("resume") > 0;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (resume) {
    WCS_REQUIRE(!vm.count("force"), "--resume and --force exclude each other (--force starts over)");
    WCS_REQUIRE(!vm.count("out") || out_dir == resume_dir, "--out: expected the --resume directory '" << resume_dir << "' or nothing, got '" << out_dir << "'");
    out_dir = resume_dir;
  } else {
    WCS_REQUIRE(vm.count("scenario"), "the option '--scenario' is required but missing");
    WCS_REQUIRE(vm.count("out"), "the option '--out' is required but missing");
  }
  // The run's state while it goes (scenario.yaml, checkpoint.json, train.csv so far) lives in
  // PARENT/.NAME.resume beside --out, which is written only at the end, in one step: --out holds
  // the whole earlier result or the whole new one (docs/reliability.md).
  const std::string work = formats::BesidePath(out_dir, ".resume");
  // A run folder of wcs 0.1 kept its state in --out itself; it is resumed from there.
  const bool legacy = !fs::exists(work, ec) && (fs::exists(formats::CheckpointPath(out_dir), ec) ||
                                                (fs::exists(out_dir + "/scenario.yaml", ec) && !fs::exists(out_dir + "/policy.json", ec)));
  const std::string state = legacy ? out_dir : work;  // where an interrupted run's state is read
  bool from_start = false;  // --resume of a run that wrote no checkpoint yet
  formats::TrainCheckpoint checkpoint;
  if (resume) {
    // A run killed before its first checkpoint left scenario.yaml (written first) and no
    // checkpoint: it is started from the beginning, which gives the bytes of an uninterrupted run.
    from_start = !fs::exists(formats::CheckpointPath(state), ec) && fs::exists(state + "/scenario.yaml", ec);
    if (!from_start) checkpoint = formats::ReadCheckpoint(state);
    if (scenario_path.empty()) scenario_path = state + "/scenario.yaml";
  } else {
    WCS_REQUIRE(vm.count("force") || !(fs::exists(formats::CheckpointPath(state), ec) || fs::exists(work + "/scenario.yaml", ec)),
                "--out: '" << out_dir << "' holds an interrupted run (" << formats::CheckpointPath(state)
                           << "): continue it with --resume " << out_dir << " or start over with --force");
    formats::CheckOutputDirectory(out_dir, kRunFiles, vm.count("force") > 0);
  }

  studies::TrainJob job;
  job.scenario = formats::LoadScenario(scenario_path, overrides);
  if (vm.count("seed")) job.scenario.spec.seed = static_cast<std::uint64_t>(seed);
  job.learner = learner_flags.Resolve(job.scenario, vm, /*paper_pretrain=*/true);
  job.learner.train.threads = threads;
  job.learner.train.seed = job.scenario.spec.seed;
  job.checkpoint_dir = work;
  job.checkpoint_every = static_cast<int>(checkpoint_every);
  job.max_bad_steps = static_cast<int>(max_bad_steps);
  job.stop_requested = [] { return g_stop_signal != 0; };
  studies::CheckTrainJob(job);  // sizes and memory, before anything is written
  // One run per --out at a time: a second train into it is refused while this one runs.
  const formats::OutputDirectory lock(out_dir, formats::OutputOptions{/*staged=*/false, /*lock=*/true, /*keep_files=*/true});
  if (resume && from_start) {
    const std::string written = formats::ReadTextFile(state + "/scenario.yaml");
    const std::string diff = formats::FirstDifference(written, studies::TrainConfiguration(job));
    WCS_REQUIRE(diff.empty(), "--resume: " << state << "/scenario.yaml (a run stopped before its first checkpoint) was made with "
                                           "another scenario or other learner flags (first difference: "
                                        << diff << "); resume with the original scenario and flags, or start over with --force");
  }
  if (resume && !from_start) {
    studies::CheckResumable(job, checkpoint, state);
    job.resume = &checkpoint;
  }
  // A failure before the first checkpoint leaves nothing to resume: the state folder goes.
  struct DropEmptyState {
    const std::string& work;
    bool keep = false;
    ~DropEmptyState() {
      std::error_code e;
      if (!keep && !fs::exists(formats::CheckpointPath(work), e)) fs::remove_all(work, e);
    }
  } drop{work};
  if (!resume || legacy) fs::remove_all(work, ec);  // an old interrupted run's (with --force); a 0.1 run's state is copied in
  formats::EnsureDirectory(work);
  // A run killed while writing leaves its temporary files (NAME.tmp.PID) behind; this run owns
  // the folder and rewrites every file, so they go.
  for (const auto& entry : fs::directory_iterator(work, ec))
    if (entry.is_regular_file(ec) && entry.path().filename().string().find(".tmp.") != std::string::npos) fs::remove(entry.path(), ec);
  if (legacy && resume && !from_start && fs::exists(out_dir + "/train.csv", ec))
    formats::WriteFileAtomic(work + "/train.csv", formats::ReadTextFile(out_dir + "/train.csv"));
  if (!resume || from_start || legacy) {
    // The resolved scenario first: it is what --resume DIR loads when no scenario is given.
    formats::WriteFileAtomic(work + "/scenario.yaml", studies::TrainConfiguration(job));
  }
  if (legacy && resume && !from_start) formats::WriteCheckpoint(work, checkpoint);

  Progress progress(job.learner.train.iterations, vm.count("quiet") > 0);
  studies::TrainResult result;
  {
    StopSignals signals;
    try {
      result = studies::RunTrainJob(job, [&](const rl::IterationStats& s) { progress.Update(s); });
      progress.Finish();
    } catch (const studies::TrainingStopped& stopped) {
      progress.Finish();
      const int sig = g_stop_signal;
      std::fprintf(stderr, "wcs train: stopped by %s after %d of %d iterations; checkpoint in %s; continue with: wcs train --resume %s\n",
                   sig == SIGINT ? "SIGINT" : "SIGTERM", stopped.iterations_done, job.learner.train.iterations,
                   formats::CheckpointPath(work).c_str(), out_dir.c_str());
      drop.keep = true;
      return 128 + sig;  // the shell's convention for "ended by this signal"
    }
  }
  {
    // The results in a staging folder beside --out, put in place in one step; then the state
    // folder goes (a kill in between leaves it: a resume recomputes the same bytes).
    formats::OutputDirectory out(out_dir, formats::OutputOptions{/*staged=*/true, /*lock=*/false, /*keep_files=*/true});
    fs::remove(formats::CheckpointPath(out.path()), ec);  // a 0.1 run's, or one of an earlier run
    studies::WriteTrainOutputs(out.path(), job, result);
    // The learning curve against the built-in policies, evaluated on the training cost, and the report.
    studies::WriteTrainReport(out.path(), job, result, studies::RunInfo{"train", CommandLine("train", args), result.seconds},
                              vm.count("no-figures") == 0);
    out.Commit();
  }
  drop.keep = true;
  fs::remove_all(work, ec);
  if (!vm.count("quiet"))
    std::printf("trained %d iterations x %d episodes x %d steps in %.1f s; final mean training cost %.6g\nresults in %s\n",
                job.learner.train.iterations, result.episodes, result.horizon, result.seconds,
                result.history.empty() ? 0.0 : result.history.back().mean_cost, out_dir.c_str());
  return 0;
}

}  // namespace wcs::app

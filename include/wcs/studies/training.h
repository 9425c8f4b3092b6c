#pragma once
// Training as a job the commands share (train, reproduce, later sweeps): inputs, results, files.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "wcs/formats/checkpoint.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/reinforce.h"

namespace wcs::studies {

struct TrainJob {
  formats::LoadedScenario scenario;
  rl::LearnerSpec learner;
  /// Run directory for checkpoint.json and train.csv-so-far; empty: no checkpoints.
  std::string checkpoint_dir;
  int checkpoint_every = 50;      ///< iterations between checkpoints (0: only when stopped)
  const formats::TrainCheckpoint* resume = nullptr;  ///< continue from this state instead of starting
  /// Training stops with wcs::NumericalError after this many consecutive skipped updates
  /// (non-finite gradient, or every episode of the batch diverged); 0 never stops.
  int max_bad_steps = 20;
  /// Polled after every iteration (and after the preparation); true: checkpoint and stop.
  std::function<bool()> stop_requested;
};

/// Thrown by RunTrainJob when stop_requested() said so, after the checkpoint was written.
struct TrainingStopped {
  int iterations_done = 0;
};

/// What the run computes, as text: the resolved scenario and the learner section (scenario.yaml).
std::string TrainConfiguration(const TrainJob& job);

/// Checks that `checkpoint` belongs to `job` (same configuration, fitting shapes); throws
/// wcs::InputError with one line naming the first difference otherwise.
void CheckResumable(const TrainJob& job, const formats::TrainCheckpoint& checkpoint, const std::string& dir);

struct TrainResult {
  std::unique_ptr<rl::System> system;
  std::unique_ptr<policy::LearnedPolicy> policy;
  rl::PretrainStats pretrain;
  std::vector<rl::IterationStats> history;
  int episodes = 0;
  int horizon = 0;
  double seconds = 0.0;
};

/// Builds the system, the policy (initialised from the seed) and trains it; or, with
/// job.resume, restores the policy and optimiser and continues at the checkpoint's iteration.
/// Writes checkpoints into job.checkpoint_dir every job.checkpoint_every iterations and when
/// stopped (then throws TrainingStopped).
/// Everything RunTrainJob checks before its first iteration, without training or writing: the
/// system builds, the network's sizes and the run's memory are within their caps
/// (docs/reliability.md). Throws wcs::InputError.
void CheckTrainJob(const TrainJob& job);

TrainResult RunTrainJob(const TrainJob& job, const std::function<void(const rl::IterationStats&)>& progress = {});

/// Writes train.csv, timing.csv, policy.json, scenario.yaml (resolved, with the learner section)
/// and train-summary.json into `dir` (created if needed), each file atomically. Everything but
/// timing.csv is a pure function of the inputs and the seed (byte-identical for any threads).
void WriteTrainOutputs(const std::string& dir, const TrainJob& job, const TrainResult& result);

}  // namespace wcs::studies

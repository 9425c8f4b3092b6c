#pragma once
// checkpoint.json: everything the training loop carries from one iteration to the next, so that
// `wcs train --resume DIR` continues an interrupted run and ends with exactly the bytes of an
// uninterrupted one (docs/training.md, "Interrupted runs").

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "wcs/rl/reinforce.h"

namespace wcs::formats {

/// The state of a run after `next_iteration` REINFORCE iterations. Random draws need no saved
/// positions: every stream is RandomStream(seed, purpose, episode, step) and iteration k uses the
/// global episodes [k N, (k + 1) N), so the iteration index is the position. The exploration std
/// and the learning rate are functions of the iteration too.
struct TrainCheckpoint {
  /// What the run computes: the resolved scenario (with its seed) and the learner section, as in
  /// scenario.yaml. A resume whose scenario or flags give other text is refused.
  std::string configuration;
  std::string scenario_name;
  std::string scenario_hash;
  std::uint64_t seed = 0;
  int next_iteration = 0;
  Eigen::VectorXd params;                  ///< policy parameters
  Eigen::VectorXd norm_offset, norm_scale; ///< the input normalisation fitted before iteration 0
  Eigen::VectorXd adam_m, adam_v;          ///< Adam's moments
  long adam_steps = 0;
  rl::PretrainStats pretrain;
  std::vector<rl::IterationStats> history; ///< the rows of train.csv so far

  /// The critic (actor-critic and PPO; the key "critic", absent with REINFORCE): its parameters,
  /// its input and target normalisation, and its Adam state.
  struct CriticState {
    Eigen::VectorXd params, norm_offset, norm_scale, adam_m, adam_v;
    double target_offset = 0.0, target_scale = 1.0;
    long adam_steps = 0;
    bool fitted = false;  ///< the normalisation is fitted on the first iteration's batch
  };
  std::optional<CriticState> critic;
  /// With an average-power constraint the history rows also hold mean_power and dual (the
  /// checkpoint's history_columns say so); the next iteration's dual variable follows from the
  /// last row (rl::Trainer::DualUpdate).
  bool constrained = false;
};

/// Writes `dir`/checkpoint.json atomically (temporary file, flush, fsync, rename).
void WriteCheckpoint(const std::string& dir, const TrainCheckpoint& c);

/// Reads `dir`/checkpoint.json. Throws wcs::InputError naming the file and the key for a missing,
/// truncated or malformed checkpoint.
TrainCheckpoint ReadCheckpoint(const std::string& dir);

/// Path of the checkpoint file in a run directory.
std::string CheckpointPath(const std::string& dir);

/// The first line where two configurations differ, as "'a' (checkpoint) vs 'b' (now)" for a
/// one-line message; empty if they are equal.
std::string FirstDifference(const std::string& checkpoint, const std::string& now);

}  // namespace wcs::formats

#pragma once
// The results folders of wcs simulate and wcs evaluate: what each writes, from an rl::Evaluation.

#include <string>
#include <vector>

#include "wcs/formats/policy_file.h"
#include "wcs/rl/evaluate.h"

namespace wcs::studies {

/// An entry of --trajectories: a test episode by its index (0-based, within the run's episodes),
/// or the best / worst episode of the reference policy.
struct TrajectoryChoice {
  enum Kind { kIndex, kBest, kWorst } kind = kIndex;
  int episode = 0;  ///< kIndex only
};

/// Parses "0,17,best,worst" (spaces ignored, no entry twice). Throws wcs::InputError naming
/// `flag` and the entry: "--trajectories: expected an episode index 0..N-1, best or worst, got
/// 'x' in '0,x'". `episodes` (the run's N) bounds the indices.
std::vector<TrajectoryChoice> ParseTrajectoryList(const std::string& flag, const std::string& text, int episodes);

/// A chosen episode: its index and how it was chosen ("17", "best", "17, worst" when two entries
/// name the same episode).
struct ChosenEpisode {
  int episode = 0;
  std::string label;
};

/// The episodes of `choices` in their order, one entry per distinct episode. best / worst: the
/// episode of least / largest test cost of the reference policy (ev.reference(), the policy the
/// paired statistics compare with) among the episodes where it did not diverge, the first such on
/// ties; left out with a warning on stderr when it diverged in every episode.
std::vector<ChosenEpisode> ResolveTrajectories(const std::vector<TrajectoryChoice>& choices, const rl::Evaluation& ev);

/// The trajectories of one chosen episode, one per policy of the evaluation (in its order), and
/// each policy's test cost of that episode.
struct EpisodeTrajectories {
  ChosenEpisode chosen;
  std::vector<rl::Trajectory> trajectories;
};

/// Reruns each chosen episode of `ev` for `first` (when given) and the policies named in `names`
/// (the policies of the evaluation, in its order), recording the trajectories. An episode's
/// random draws depend only on (seed, episode), so each policy meets the draws of that episode in
/// the evaluation, on common random numbers, and its cost is the evaluation's.
std::vector<EpisodeTrajectories> RecordTrajectories(const rl::System& system, const policy::AllocationPolicy* first,
                                                    const std::vector<std::string>& names, const rl::Evaluation& ev,
                                                    const std::vector<ChosenEpisode>& chosen);

/// trajectory-POLICY.csv (episode 0, the name before 0.2.0) or trajectory-POLICY-episode-E.csv.
std::string TrajectoryFileName(const std::string& policy, int episode);

/// Writes every policy's trajectory of every chosen episode (formats::TrajectoryCsv, file names
/// of TrajectoryFileName) and trajectories.csv: one row per chosen episode (choice, episode, then
/// each policy's test cost of it).
void WriteTrajectories(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                       const std::vector<EpisodeTrajectories>& episodes);

/// Files of a simulate run; CheckOutputDirectory refuses a folder holding one of them.
extern const std::vector<std::string> kSimulationFiles;
/// Files of an evaluate run.
extern const std::vector<std::string> kEvaluationFiles;

/// trajectory-POLICY.csv (formats::TrajectoryCsv) for every policy whose evaluation recorded a
/// trajectory (episode ev.options.first_episode), into `dir`; returns the file names written.
std::vector<std::string> WriteTrajectories(const std::string& dir, const rl::System& system, const rl::Evaluation& ev);

/// wcs simulate --out: scenario.yaml (resolved), costs.csv, trajectory-POLICY.csv (episode 0, when
/// the evaluation recorded trajectories; wcs simulate writes them with WriteTrajectories) and summary.json, into `dir` (created), each atomically.
void WriteSimulationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev);

/// wcs evaluate --out: scenario.yaml, eval.csv, trajectory-POLICY.csv (as simulate's) and summary.json (with the policy file's origin
/// when a trained policy was evaluated: `policy_file` non-empty; with `learned`, also its head and action mode,
/// "policy_head" and "action": {"mode", "std"}).
void WriteEvaluationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                            const std::string& policy_file, const formats::PolicyFileInfo& policy_info,
                            const policy::LearnedPolicy* learned = nullptr);

}  // namespace wcs::studies

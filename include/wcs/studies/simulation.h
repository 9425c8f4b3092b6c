#pragma once
// The results folders of wcs simulate and wcs evaluate: what each writes, from an rl::Evaluation.

#include <string>
#include <vector>

#include "wcs/formats/policy_file.h"
#include "wcs/rl/evaluate.h"

namespace wcs::studies {

/// Files of a simulate run; CheckOutputDirectory refuses a folder holding one of them.
extern const std::vector<std::string> kSimulationFiles;
/// Files of an evaluate run.
extern const std::vector<std::string> kEvaluationFiles;

/// trajectory-POLICY.csv (formats::TrajectoryCsv) for every policy whose evaluation recorded a
/// trajectory (episode ev.options.first_episode), into `dir`; returns the file names written.
std::vector<std::string> WriteTrajectories(const std::string& dir, const rl::System& system, const rl::Evaluation& ev);

/// wcs simulate --out: scenario.yaml (resolved), costs.csv, trajectory-POLICY.csv (episode 0, when
/// the evaluation recorded trajectories) and summary.json, into `dir` (created), each atomically.
void WriteSimulationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev);

/// wcs evaluate --out: scenario.yaml, eval.csv, trajectory-POLICY.csv (as simulate's) and summary.json (with the policy file's origin
/// when a trained policy was evaluated: `policy_file` non-empty).
void WriteEvaluationOutputs(const std::string& dir, const rl::System& system, const rl::Evaluation& ev,
                            const std::string& policy_file, const formats::PolicyFileInfo& policy_info);

}  // namespace wcs::studies

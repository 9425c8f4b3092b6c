#pragma once
// Parameter sweeps (docs/sweeps.md): a sweep file names a base scenario, a grid and/or zipped
// lists of values for scenario key paths, replicate seeds and what each point runs. The work is
// split into runs (one point, one seed), each written into its own folder and marked complete by
// a `done` file renamed into place last, so an interrupted sweep resumes where it stopped.

#include <cstdint>
#include <string>
#include <vector>

#include "wcs/formats/sweep_file.h"

namespace wcs::studies {
// The sweep file's types (formats/sweep_file.h), under the names this header always used.
using formats::LoadSweep;
using formats::SweepKind;
using formats::SweepOverride;
using formats::SweepPoint;
using formats::SweepSpec;
using formats::SweepValue;

/// One run: a point and a replicate seed.
struct SweepRun {
  int index = 0;  ///< point * seeds + k: the order of sweep.csv and of shard assignment
  int point = 0;
  std::uint64_t seed = 0;
  std::string dir;   ///< relative to the sweep's output folder: runs/POINT/seed-S
  std::string hash;  ///< of everything the run's result depends on (resolved scenario, learner, seed)
};

struct SweepPlan {
  SweepSpec spec;
  std::vector<SweepRun> runs;
  std::vector<std::string> columns;  ///< sweep.csv header
  std::vector<std::string> policy_columns;  ///< policies in the result columns, in order
  std::string hash;  ///< of the whole plan (recorded in plan.json; a changed sweep is refused)
};

/// Loads and validates every point's scenario (BuildSystem included) and lists the runs. An error
/// in a swept value names its place in the sweep file.
SweepPlan PlanSweep(const SweepSpec& spec);

/// Shard `i` of `n` (0-based) holds the runs with index % n == i.
bool InShard(const SweepRun& run, int shard, int shards);

/// Checks `dir` against an existing plan.json (same hash, else an error unless `force`) and
/// writes plan.json and a copy of the sweep file. Creates `dir`.
void PrepareSweepDirectory(const std::string& dir, const SweepPlan& plan, bool force);

/// True when the run's done marker exists and records the run's hash.
bool RunIsDone(const std::string& dir, const std::string& run_dir, const std::string& hash);

/// Executes one run into dir/run.dir (evaluation, or training then evaluation), writing its
/// files atomically and the done marker last. Returns the seconds it took.
double ExecuteRun(const std::string& dir, const SweepPlan& plan, const SweepRun& run, int threads);

/// Rebuilds dir/sweep.csv (and summary.csv and the figures when the sweep has one or two axes)
/// from plan.json and the done runs, then report.html (WriteReportPage: `command_line`, else
/// "wcs sweep --merge DIR", the plan, seeds, runs done and their summed time, the blocks "status",
/// "summary" (summary.csv) and "runs" (sweep.csv), the figures drawn by this merge with ids
/// fig-sweep-cost and fig-sweep-ratio, the sweep file "sweep-file" and the base scenario resolved
/// with the fixed overrides "scenario"), every file written atomically. Returns the number of
/// done runs.
int MergeSweep(const std::string& dir, bool figures, const std::string& command_line = "");

/// What is done, pending and failed, from plan.json and the markers; per shard with `shards` > 1.
std::string SweepStatus(const std::string& dir, int shards);

}  // namespace wcs::studies

#pragma once
// Executing a planned sweep (sweep.h) on this machine: the runs of one shard that are not done,
// run by a pool of jobs, a failed run recorded in its folder as error.txt (the sweep goes on),
// then sweep.csv merged. A transport that hands runs out elsewhere (wcs sweep under MPI) uses
// PendingRuns and RunAndRecord for its own scheduling.

#include <functional>
#include <string>
#include <vector>

#include "wcs/studies/sweep.h"

namespace wcs::studies {

/// The runs of shard `shard` of `shards` (InShard) whose done marker is missing or stale, in index
/// order; `*already` is set to the number of done ones.
std::vector<SweepRun> PendingRuns(const std::string& dir, const SweepPlan& plan, int shard, int shards, int* already);

/// The outcome of one run.
struct RunOutcome {
  double seconds = 0.0;  ///< when it succeeded
  std::string error;     ///< empty when it succeeded
  bool write_failure = false;  ///< it failed writing its outputs (formats::WriteError: a full disk)
};

/// ExecuteRun, turning an exception into dir/run.dir/error.txt (its message and a newline; a
/// failure to write that is ignored) and RunOutcome::error.
RunOutcome RunAndRecord(const std::string& dir, const SweepPlan& plan, const SweepRun& run, int threads);

/// "[FINISHED/TOTAL]WHO RUN: done in S s" or "...: FAILED: ERROR", the progress line of a run.
std::string RunLine(int finished, int total, const std::string& who, const SweepRun& run, const RunOutcome& outcome);

struct LocalSweepOptions {
  int shard = 0, shards = 1;  ///< run only shard `shard` of `shards`
  int jobs = 1;               ///< runs at the same time
  int threads = 1;            ///< worker threads per run (results do not depend on it)
  bool force = false;         ///< PrepareSweepDirectory's force
  bool figures = true;        ///< MergeSweep's figures
  std::string command_line;   ///< for report.html (MergeSweep)
};

struct LocalSweepResult {
  int done = 0;    ///< done runs after the merge (all shards)
  int failed = 0;  ///< runs of this call that failed
};

/// Prepares `dir` (PrepareSweepDirectory), runs the pending runs of the shard with `jobs` worker
/// threads and merges sweep.csv (MergeSweep). A run that cannot write its outputs (a full disk)
/// stops the sweep: the runs under way finish, no other starts, nothing is merged, and the first
/// such error is thrown (std::runtime_error "cannot write PATH: REASON"). `progress` (may be empty; called from the workers,
/// one call at a time) receives a line on what is to run, then RunLine of every finished run,
/// with `failure` true for the failed ones.
LocalSweepResult RunSweepLocally(const std::string& dir, const SweepPlan& plan, const LocalSweepOptions& options,
                                 const std::function<void(const std::string& line, bool failure)>& progress);

}  // namespace wcs::studies

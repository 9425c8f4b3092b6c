#pragma once
// Parameter sweeps (docs/sweeps.md): a sweep file names a base scenario, a grid and/or zipped
// lists of values for scenario key paths, replicate seeds and what each point runs. The work is
// split into runs (one point, one seed), each written into its own folder and marked complete by
// a `done` file renamed into place last, so an interrupted sweep resumes where it stopped.

#include <cstdint>
#include <string>
#include <vector>

namespace wcs::studies {

enum class SweepKind { kBaselines, kTrain };

/// One swept value: key path, value (YAML text) and where the sweep file wrote it.
struct SweepValue {
  std::string key;
  std::string value;
  std::string where;  ///< "SWEEP.yaml:LINE: grid.KEY[i]"
};

/// A point of the sweep: one value per swept key, in column order.
struct SweepPoint {
  int index = 0;
  std::vector<SweepValue> values;
  std::string name;  ///< folder name, "p003_power_budget-4_..." (unique by the index)
};

/// A fixed override applied to every point (the sweep file's set: and learner:, then --set).
struct SweepOverride {
  std::string text;   ///< "KEY.PATH=VALUE"
  std::string where;  ///< "SWEEP.yaml:LINE: set.KEY", or "" for one from the command line
};

/// A sweep file, read and checked (each error one line "FILE:LINE: KEY: ...").
struct SweepSpec {
  std::string path;       ///< the sweep file, as given
  std::string base;       ///< the base scenario, resolved against the sweep file's folder
  std::string name;
  SweepKind kind = SweepKind::kBaselines;
  std::string preset = "tuned";  ///< learner defaults for kind train: tuned or paper
  std::vector<std::string> policies;  ///< baselines evaluated (all by default)
  std::vector<std::string> keys;      ///< swept keys, in column order (grid keys, then zip keys)
  /// Axes of the cartesian product: each grid key is one axis, the zip block (all its keys
  /// advancing together) is one more; the figure uses the first one or two.
  std::vector<std::vector<std::string>> axes;
  std::vector<SweepOverride> fixed;
  std::vector<SweepPoint> points;
  std::vector<std::uint64_t> seeds;  ///< explicit replicate seeds, or empty with seed_count
  int seed_count = 1;                ///< seeds: N means the scenario's seed + 0..N-1
};

/// Reads a sweep file; `extra` are command-line overrides applied to every point after the
/// sweep's own. Throws wcs::InputError.
SweepSpec LoadSweep(const std::string& path, const std::vector<std::string>& extra);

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
/// from plan.json and the done runs. Returns the number of done runs.
int MergeSweep(const std::string& dir, bool figures);

/// What is done, pending and failed, from plan.json and the markers; per shard with `shards` > 1.
std::string SweepStatus(const std::string& dir, int shards);

}  // namespace wcs::studies

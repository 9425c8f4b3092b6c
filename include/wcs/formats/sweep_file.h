#pragma once
// Sweep files (docs/sweeps.md): a base scenario, a grid and/or zipped lists of values for
// scenario key paths, replicate seeds and what each point runs, read and checked (each error one
// line "FILE:LINE: KEY: ..."). Running a sweep is studies/sweep.h.

#include <cstdint>
#include <string>
#include <vector>

namespace wcs::formats {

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

}  // namespace wcs::formats

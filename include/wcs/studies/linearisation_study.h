#pragma once
// The linearisation-error study (docs/linearisation-study.md): the nonlinear and the linearised
// closed loops of one scenario side by side on common random numbers, over a grid of initial-state
// amplitudes and process-noise scales, and the learned-policy cross-check.
//
// Definitions used throughout (the doc states them for users):
//   amplitude a:   x_0 = x* + (a / sigma_ref) L z, z ~ N(0, I) the scenario's initial-state draw of
//                  the episode, L L' = S0 per plant, sigma_ref = sqrt(largest eigenvalue of any
//                  plant's S0). So the shape of the initial distribution is the scenario's and its
//                  largest standard deviation is a (in that state's unit). The same z is used for
//                  every a, so with no process noise the error is a deterministic function of a.
//   noise scale s: w_k ~ N(0, s^2 W): the scenario's process-noise covariance times s^2.
//   error:         e_{k} = x_nonlinear,k - x_linearised,k, stacked over plants, k = 1..T;
//                  RMS over episodes, steps and state entries, max |entry| over all of them.

#include <cstdint>
#include <string>
#include <vector>

#include "wcs/policy/policy.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/simulate.h"
#include "wcs/rl/statistics.h"

namespace wcs::studies {

/// A box around the operating point the state should stay in: |x_{i,j} - x*_{i,j}| <= bound for
/// the listed state entries j of the listed plants i.
struct ValidityRegion {
  struct Bound {
    int plant = 0;  ///< index into System::plants()
    int entry = 0;  ///< state entry of that plant
    double bound = 0.0;
  };
  std::vector<Bound> bounds;
  std::string text;  ///< as given or as defaulted, for outputs ("" when the region is empty)

  bool empty() const { return bounds.empty(); }
  /// True when the stacked state x (state_dim) lies inside.
  bool Contains(const rl::System& system, const Eigen::Ref<const rl::Vector>& x) const;
};

/// Parses "[PLANT.]xJ:BOUND,..." (e.g. "x0:1.5708" for entry 0 of every plant that has one, or
/// "pend1.x0:0.5,pend2.x0:0.5"). Throws wcs::InputError naming `flag`, the entry and what was
/// expected (an unknown plant, an entry past the plant's state, a bound that is not > 0).
ValidityRegion ParseValidityRegion(const std::string& flag, const std::string& text, const rl::System& system);

/// The default region: the angle of every pendulum (x0) and the pole angle of every cart-pole
/// (x2) within pi/2 of the operating point (the pendulum past horizontal); empty when the
/// scenario has neither.
ValidityRegion DefaultValidityRegion(const rl::System& system);

/// sigma_ref: the square root of the largest eigenvalue of any plant's initial covariance S0.
/// Throws wcs::InputError when every S0 is zero (then no amplitude can be set).
double InitialScaleReference(const rl::System& system);

/// The spec with `dynamics` and the process noise scaled: W -> noise_scale^2 W for every plant.
rl::ScenarioSpec StudyVariant(const rl::ScenarioSpec& spec, rl::Dynamics dynamics, double noise_scale);

/// How the linearised loop gets its allocation.
enum class AllocationCoupling {
  kOwn,     ///< each loop's policy sees its own (observed) state: the two loops are what they are
  kShared,  ///< the linearised loop receives the nonlinear loop's allocation, so with common
            ///< random numbers both loops have the same packet outcomes (isolates the dynamics)
};

const char* ToString(AllocationCoupling c);

struct StudyOptions {
  std::vector<double> amplitudes;            ///< each > 0
  std::vector<double> noise_scales = {1.0};  ///< each >= 0
  int episodes = 500;
  int horizon = 60;
  std::uint64_t seed = 1;
  int threads = 1;  ///< results are identical for any value
  AllocationCoupling allocation = AllocationCoupling::kOwn;
  /// The statistics' options (docs/statistics.md); their seed and threads are replaced by `seed`
  /// and `threads`.
  rl::StatisticsOptions statistics;

  /// Throws wcs::InputError naming the option.
  void Validate() const;
};

/// One row of study.csv.
struct StudyPoint {
  double amplitude = 0.0;
  double noise_scale = 0.0;
  int episodes = 0;
  int excluded = 0;          ///< episodes where either loop diverged; left out of everything below
  double rms_error = 0.0;    ///< sqrt(mean over episodes, k = 1..T and state entries of e^2)
  double max_error = 0.0;    ///< max |e| over the same
  rl::CostSummary cost_nonlinear;   ///< test cost sum_{t=1}^T r_t
  rl::CostSummary cost_linearised;
  double relative_gap = 0.0;     ///< mean J_nl / mean J_lin - 1
  double relative_gap_se = 0.0;  ///< delta-method standard error of the ratio, paired episodes
  double left_nonlinear = 0.0;   ///< fraction of episodes whose nonlinear state left the region (k = 0..T)
  double left_linearised = 0.0;  ///< same for the linearised loop
  double packet_disagreement = 0.0;  ///< fraction of (episode, step, plant) with different packet outcomes
  /// rl::ComputeStatistics of the two loops' costs over the episodes not excluded, policies[0] the
  /// nonlinear loop and policies[1] the linearised one, the reference: mean with its bootstrap
  /// interval, median, quantiles, and paired[0] the ratio J_nl / J_lin with its interval and the
  /// win rate (the fraction of episodes where the nonlinear loop costs less).
  rl::Statistics statistics;
};

/// Runs both closed loops for every amplitude x noise scale (amplitudes varying fastest) under
/// `policy` (built for a system of this scenario; it must depend only on the layout, which both
/// modes share). `spec` is the scenario in any dynamics mode; its plants must all be valid in
/// nonlinear and linearised mode. The validity region may be empty (then left_* are NaN).
std::vector<StudyPoint> StudyLinearisationError(const rl::ScenarioSpec& spec, const policy::AllocationPolicy& policy,
                                              const ValidityRegion& region, const StudyOptions& options);

/// One policy on one system with every episode's x_0 set by `amplitude` as above.
struct AmplitudeEvaluation {
  rl::Vector cost;                      ///< per episode, sum_{t=1}^T r_t
  std::vector<unsigned char> diverged;  ///< per episode
  std::vector<unsigned char> left;      ///< per episode: left the validity region at some k = 0..T
};
AmplitudeEvaluation EvaluateAtAmplitude(const rl::System& system, const policy::AllocationPolicy& policy,
                                        const ValidityRegion& region, double amplitude, const StudyOptions& options);

/// mean(a) / mean(b) - 1 over the episodes not excluded (paired: the same episodes, common random
/// numbers), with the delta-method standard error of the ratio, sqrt(var(a - R b) / n) / |mean(b)|.
struct PairedGap {
  double gap = 0.0;
  double std_error = 0.0;
};
PairedGap RelativeGap(const rl::Vector& a, const rl::Vector& b, const std::vector<unsigned char>& excluded);

/// Least-squares slope of log(y) against log(x) over the points with x in [x_lo, x_hi] and y > 0;
/// NaN when fewer than two such points.
double LogLogSlope(const std::vector<double>& x, const std::vector<double>& y, double x_lo, double x_hi);

/// The statistics options of a study: options.statistics with its seed and threads.
rl::StatisticsOptions StudyStatisticsOptions(const StudyOptions& options);

/// study.csv: header and one row per point: the columns before 0.2.0 (amplitude, noise_scale,
/// episodes, excluded, rms_error, max_error, nonlinear.mean, nonlinear.std_error,
/// linearised.mean, linearised.std_error, relative_gap, relative_gap_se, left_region.nonlinear,
/// left_region.linearised, packet_disagreement), then for each loop L in nonlinear, linearised:
/// L.mean_lower, L.mean_upper, L.median, L.quantile_90, L.quantile_99, and ratio, ratio_lower,
/// ratio_upper, win_rate_nonlinear (point.statistics).
std::string StudyCsv(const std::vector<StudyPoint>& points);

/// fig-linearisation.csv: one block per noise scale (in order of first appearance, separated by two
/// blank lines, gnuplot's `index`), rows sorted by amplitude: amplitude, |relative_gap|,
/// rms_error, max_error.
std::string StudyFigureData(const std::vector<StudyPoint>& points);

/// The gnuplot script of fig-linearisation.png (reads fig-linearisation.csv in the same directory): the
/// |relative cost gap| and the RMS and max trajectory error against amplitude, log-log, one curve
/// per noise scale, with reference slopes 2 and 3.
std::string StudyFigureScript(const std::vector<StudyPoint>& points, const std::string& title);

}  // namespace wcs::studies

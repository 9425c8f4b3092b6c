#include "wcs/studies/linearisation_study.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <numeric>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/studies/figures.h"

namespace wcs::studies {

namespace {

constexpr int kChunk = 128;  // episodes per work item; fixed so results never depend on threads
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kHalfPi = 1.5707963267948966;

// Per-episode results of running one or two closed loops side by side.
struct EpisodeRecords {
  rl::Vector cost_a, cost_b;
  std::vector<unsigned char> diverged_a, diverged_b, left_a, left_b;
  rl::Vector sq_error;   // sum over k = 1..T and state entries of (x_a - x_b)^2
  rl::Vector max_error;  // max |x_a - x_b| over the same
  std::vector<long long> packet_diff;
};

// Runs `a` (and, if given, `b` in lockstep on the same random draws) under `policy`, every episode
// starting from x* + scale L z. With `b` and kShared, b receives a's allocation.
EpisodeRecords RunLoops(const rl::System& a, const rl::System* b, const policy::AllocationPolicy& policy,
                        const ValidityRegion& region, double scale, const StudyOptions& o) {
  const int N = o.episodes, T = o.horizon, m = a.m();
  EpisodeRecords r;
  r.cost_a.setZero(N);
  r.diverged_a.assign(N, 0);
  r.left_a.assign(N, 0);
  if (b) {
    r.cost_b.setZero(N);
    r.diverged_b.assign(N, 0);
    r.left_b.assign(N, 0);
    r.sq_error.setZero(N);
    r.max_error.setZero(N);
    r.packet_diff.assign(N, 0);
  }
  const int chunks = (N + kChunk - 1) / kChunk;
  std::exception_ptr failure;
#pragma omp parallel num_threads(o.threads)
  {
    const int cap = std::min(kChunk, N);
    rl::Environment env_a(a, cap);
    std::unique_ptr<rl::Environment> env_b = b ? std::make_unique<rl::Environment>(*b, cap) : nullptr;
    rl::Matrix pa(m, cap), pb(m, cap);
    rl::Vector scales(cap);
#pragma omp for schedule(dynamic, 1)
    for (int c = 0; c < chunks; ++c) {
      try {
        const int first = c * kChunk;
        const int n = std::min(kChunk, N - first);
        scales.head(n).setConstant(scale);
        const rl::Vector s = scales.head(n);
        env_a.Reset(o.seed, static_cast<std::uint64_t>(first), n, &s);
        if (env_b) env_b->Reset(o.seed, static_cast<std::uint64_t>(first), n, &s);
        auto check_region = [&](int e) {
          if (region.empty()) return;
          if (!region.Contains(a, env_a.x().col(e))) r.left_a[first + e] = 1;
          if (env_b && !region.Contains(*b, env_b->x().col(e))) r.left_b[first + e] = 1;
        };
        for (int e = 0; e < n; ++e) check_region(e);
        for (int t = 0; t < T; ++t) {
          env_a.Observe();
          auto pa_n = pa.leftCols(n);
          policy.Allocate(env_a.observation(), pa_n);
          if (env_b) {
            env_b->Observe();
            auto pb_n = pb.leftCols(n);
            if (o.allocation == AllocationCoupling::kShared) pb_n = pa_n;
            else policy.Allocate(env_b->observation(), pb_n);
          }
          env_a.Step(pa_n);
          r.cost_a.segment(first, n) += env_a.stage_cost();
          if (env_b) {
            env_b->Step(pb.leftCols(n));
            r.cost_b.segment(first, n) += env_b->stage_cost();
            for (int e = 0; e < n; ++e) {
              const auto diff = env_a.x().col(e) - env_b->x().col(e);
              r.sq_error[first + e] += diff.squaredNorm();
              r.max_error[first + e] = std::max(r.max_error[first + e], diff.cwiseAbs().maxCoeff());
              for (int i = 0; i < m; ++i)
                if (env_a.success()(i, e) != env_b->success()(i, e)) ++r.packet_diff[first + e];
            }
          }
          for (int e = 0; e < n; ++e) check_region(e);
        }
        for (int e = 0; e < n; ++e) {
          r.diverged_a[first + e] = env_a.diverged(e) ? 1 : 0;
          if (env_b) r.diverged_b[first + e] = env_b->diverged(e) ? 1 : 0;
        }
      } catch (...) {
#pragma omp critical(wcs_linearisation_study_failure)
        if (!failure) failure = std::current_exception();
      }
    }
  }
  if (failure) std::rethrow_exception(failure);
  return r;
}

double Fraction(const std::vector<unsigned char>& flags, const std::vector<unsigned char>& excluded) {
  long long k = 0, n = 0;
  for (std::size_t e = 0; e < flags.size(); ++e) {
    if (excluded[e]) continue;
    ++n;
    k += flags[e];
  }
  return n ? static_cast<double>(k) / static_cast<double>(n) : kNaN;
}

}  // namespace

bool ValidityRegion::Contains(const rl::System& system, const Eigen::Ref<const rl::Vector>& x) const {
  for (const Bound& b : bounds) {
    const rl::PlantModel& pm = system.plants()[b.plant];
    // Written so that a NaN state counts as outside.
    if (!(std::abs(x[pm.offset + b.entry] - pm.x_op[b.entry]) <= b.bound)) return false;
  }
  return true;
}

ValidityRegion ParseValidityRegion(const std::string& flag, const std::string& text, const rl::System& system) {
  ValidityRegion region;
  region.text = text;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(std::remove(item.begin(), item.end(), ' '), item.end());
    const std::string hint = " (expected [PLANT.]xJ:BOUND, e.g. x0:1.5708)";
    const auto colon = item.find(':');
    WCS_REQUIRE(colon != std::string::npos, flag << ": '" << item << "': no ':BOUND'" << hint);
    std::string target = item.substr(0, colon);
    const std::string bound_text = item.substr(colon + 1);
    std::string plant;
    const auto dot = target.rfind('.');
    if (dot != std::string::npos) {
      plant = target.substr(0, dot);
      target = target.substr(dot + 1);
    }
    WCS_REQUIRE(target.size() >= 2 && target[0] == 'x' &&
                    std::all_of(target.begin() + 1, target.end(), [](char ch) { return ch >= '0' && ch <= '9'; }),
                flag << ": '" << item << "': '" << target << "' is not a state entry xJ" << hint);
    WCS_REQUIRE(target.size() <= 6, flag << ": '" << item << "': state entry index too large");
    const int entry = std::stoi(target.substr(1));
    double bound = kNaN;
    std::size_t used = 0;
    try {
      bound = std::stod(bound_text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    WCS_REQUIRE(used == bound_text.size() && used > 0 && std::isfinite(bound) && bound > 0,
                flag << ": '" << item << "': expected a bound > 0, got '" << bound_text << "'");
    bool matched = false;
    for (int i = 0; i < system.m(); ++i) {
      const rl::PlantModel& pm = system.plants()[i];
      if (!plant.empty() && pm.name != plant) continue;
      if (entry >= pm.n) {
        WCS_REQUIRE(plant.empty(), flag << ": '" << item << "': plant " << plant << " has " << pm.n
                                        << " state entries (x0..x" << pm.n - 1 << "), no x" << entry);
        continue;
      }
      region.bounds.push_back({i, entry, bound});
      matched = true;
    }
    WCS_REQUIRE(!plant.empty() || matched, flag << ": '" << item << "': no plant has a state entry x" << entry);
    WCS_REQUIRE(plant.empty() || matched, flag << ": '" << item << "': no plant named '" << plant << "'");
  }
  WCS_REQUIRE(!region.bounds.empty(), flag << ": expected at least one [PLANT.]xJ:BOUND, got '" << text << "'");
  return region;
}

ValidityRegion DefaultValidityRegion(const rl::System& system) {
  ValidityRegion region;
  bool pendulum = false, cartpole = false;
  for (int i = 0; i < system.m(); ++i) {
    const std::string model = system.plants()[i].plant->model();
    if (model == "pendulum") {
      region.bounds.push_back({i, 0, kHalfPi});
      pendulum = true;
    } else if (model == "cartpole") {
      region.bounds.push_back({i, 2, kHalfPi});
      cartpole = true;
    }
  }
  if (pendulum) region.text = "pendulum.x0:" + formats::FormatDouble(kHalfPi);
  if (cartpole) region.text += std::string(pendulum ? "," : "") + "cartpole.x2:" + formats::FormatDouble(kHalfPi);
  return region;
}

double InitialScaleReference(const rl::System& system) {
  double largest = 0.0;
  for (const rl::PlantSpec& ps : system.spec().plants) {
    Eigen::SelfAdjointEigenSolver<rl::Matrix> es(ps.initial_covariance, Eigen::EigenvaluesOnly);
    largest = std::max(largest, es.eigenvalues().maxCoeff());
  }
  WCS_REQUIRE(largest > 0.0, "every plant's initial_state covariance is zero: an initial-state amplitude scales the "
                             "scenario's initial draw, so at least one plant needs initial_state > 0");
  return std::sqrt(largest);
}

rl::ScenarioSpec StudyVariant(const rl::ScenarioSpec& spec, rl::Dynamics dynamics, double noise_scale) {
  rl::ScenarioSpec s = spec;
  s.dynamics = dynamics;
  for (rl::PlantSpec& ps : s.plants) ps.process_noise *= noise_scale * noise_scale;
  return s;
}

const char* ToString(AllocationCoupling c) { return c == AllocationCoupling::kOwn ? "own" : "shared"; }

void StudyOptions::Validate() const {
  WCS_REQUIRE(!amplitudes.empty(), "--amplitudes: expected at least one amplitude");
  for (double a : amplitudes)
    WCS_REQUIRE(std::isfinite(a) && a > 0, "--amplitudes: every amplitude must be finite and > 0, got " << a);
  WCS_REQUIRE(!noise_scales.empty(), "--noise-scale: expected at least one scale");
  for (double s : noise_scales)
    WCS_REQUIRE(std::isfinite(s) && s >= 0, "--noise-scale: every scale must be finite and >= 0, got " << s);
  WCS_REQUIRE(episodes > 0 && episodes <= 100000000, "--episodes must be in [1, 1e8], got " << episodes);
  WCS_REQUIRE(horizon > 0 && horizon <= 10000000, "--horizon must be in [1, 1e7], got " << horizon);
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
}

rl::StatisticsOptions StudyStatisticsOptions(const StudyOptions& options) {
  rl::StatisticsOptions o = options.statistics;
  o.seed = options.seed;
  o.threads = options.threads;
  return o;
}

std::vector<StudyPoint> StudyLinearisationError(const rl::ScenarioSpec& spec, const policy::AllocationPolicy& policy,
                                              const ValidityRegion& region, const StudyOptions& options) {
  options.Validate();
  std::vector<StudyPoint> points;
  for (double s : options.noise_scales) {
    const rl::System nl(StudyVariant(spec, rl::Dynamics::kNonlinear, s));
    const rl::System lin(StudyVariant(spec, rl::Dynamics::kLinearised, s));
    const double sigma_ref = InitialScaleReference(nl);
    for (double a : options.amplitudes) {
      const EpisodeRecords r = RunLoops(nl, &lin, policy, region, a / sigma_ref, options);
      StudyPoint p;
      p.amplitude = a;
      p.noise_scale = s;
      p.episodes = options.episodes;
      std::vector<unsigned char> excluded(options.episodes, 0);
      for (int e = 0; e < options.episodes; ++e)
        excluded[e] = (r.diverged_a[e] || r.diverged_b[e] || !std::isfinite(r.cost_a[e]) || !std::isfinite(r.cost_b[e]) ||
                       !std::isfinite(r.sq_error[e]))
                          ? 1
                          : 0;
      p.excluded = static_cast<int>(std::count(excluded.begin(), excluded.end(), 1));
      p.cost_nonlinear = rl::Summarise(r.cost_a, excluded);
      p.cost_linearised = rl::Summarise(r.cost_b, excluded);
      const int kept = options.episodes - p.excluded;
      const int nx = nl.state_dim();
      double sq = 0.0, mx = 0.0;
      long long packets = 0;
      for (int e = 0; e < options.episodes; ++e) {
        if (excluded[e]) continue;
        sq += r.sq_error[e];
        mx = std::max(mx, r.max_error[e]);
        packets += r.packet_diff[e];
      }
      if (kept > 0) {
        p.rms_error = std::sqrt(sq / (static_cast<double>(kept) * options.horizon * nx));
        p.max_error = mx;
        p.packet_disagreement = static_cast<double>(packets) / (static_cast<double>(kept) * options.horizon * nl.m());
        const PairedGap gap = RelativeGap(r.cost_a, r.cost_b, excluded);
        p.relative_gap = gap.gap;
        p.relative_gap_se = gap.std_error;
      } else {
        p.rms_error = p.max_error = p.packet_disagreement = p.relative_gap = p.relative_gap_se = kNaN;
      }
      p.left_nonlinear = region.empty() ? kNaN : Fraction(r.left_a, excluded);
      p.left_linearised = region.empty() ? kNaN : Fraction(r.left_b, excluded);
      p.statistics = rl::ComputeStatistics({r.cost_a, r.cost_b}, {excluded, excluded}, /*reference=*/1,
                                           StudyStatisticsOptions(options));
      points.push_back(p);
    }
  }
  return points;
}

AmplitudeEvaluation EvaluateAtAmplitude(const rl::System& system, const policy::AllocationPolicy& policy,
                                        const ValidityRegion& region, double amplitude, const StudyOptions& options) {
  WCS_REQUIRE(std::isfinite(amplitude) && amplitude > 0, "amplitude must be finite and > 0, got " << amplitude);
  EpisodeRecords r = RunLoops(system, nullptr, policy, region, amplitude / InitialScaleReference(system), options);
  AmplitudeEvaluation ev;
  ev.cost = std::move(r.cost_a);
  ev.diverged = std::move(r.diverged_a);
  ev.left = std::move(r.left_a);
  return ev;
}

PairedGap RelativeGap(const rl::Vector& a, const rl::Vector& b, const std::vector<unsigned char>& excluded) {
  WCS_CHECK(a.size() == b.size() && excluded.size() == static_cast<std::size_t>(a.size()), "size mismatch");
  double sa = 0.0, sb = 0.0;
  long long n = 0;
  for (Eigen::Index e = 0; e < a.size(); ++e) {
    if (excluded[e]) continue;
    sa += a[e];
    sb += b[e];
    ++n;
  }
  PairedGap g;
  if (n == 0) {
    g.gap = g.std_error = kNaN;
    return g;
  }
  const double ma = sa / n, mb = sb / n, R = ma / mb;
  // Ratio estimator R = mean(a) / mean(b) on paired episodes; by the delta method its variance is
  // var(a - R b) / (n mean(b)^2).
  double ss = 0.0;
  for (Eigen::Index e = 0; e < a.size(); ++e) {
    if (excluded[e]) continue;
    const double d = (a[e] - ma) - R * (b[e] - mb);
    ss += d * d;
  }
  g.gap = R - 1.0;
  g.std_error = n > 1 ? std::sqrt(ss / static_cast<double>(n - 1) / static_cast<double>(n)) / std::abs(mb) : kNaN;
  return g;
}

double LogLogSlope(const std::vector<double>& x, const std::vector<double>& y, double x_lo, double x_hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (!(x[i] >= x_lo && x[i] <= x_hi && x[i] > 0 && y[i] > 0 && std::isfinite(y[i]))) continue;
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
    ++n;
  }
  const double den = n * sxx - sx * sx;
  if (n < 2 || !(den > 0)) return kNaN;
  return (n * sxy - sx * sy) / den;
}

std::string StudyCsv(const std::vector<StudyPoint>& points) {
  std::ostringstream os;
  os << "amplitude,noise_scale,episodes,excluded,rms_error,max_error,nonlinear.mean,nonlinear.std_error,"
        "linearised.mean,linearised.std_error,relative_gap,relative_gap_se,left_region.nonlinear,"
        "left_region.linearised,packet_disagreement";
  for (const char* loop : {"nonlinear", "linearised"})
    for (const char* c : {"mean_lower", "mean_upper", "median", "quantile_90", "quantile_99"}) os << "," << loop << "." << c;
  os << ",ratio,ratio_lower,ratio_upper,win_rate_nonlinear\n";
  for (const StudyPoint& p : points) {
    os << formats::FormatDouble(p.amplitude) << "," << formats::FormatDouble(p.noise_scale) << "," << p.episodes << "," << p.excluded
       << "," << formats::FormatDouble(p.rms_error) << "," << formats::FormatDouble(p.max_error) << ","
       << formats::FormatDouble(p.cost_nonlinear.mean) << "," << formats::FormatDouble(p.cost_nonlinear.std_error) << ","
       << formats::FormatDouble(p.cost_linearised.mean) << "," << formats::FormatDouble(p.cost_linearised.std_error) << ","
       << formats::FormatDouble(p.relative_gap) << "," << formats::FormatDouble(p.relative_gap_se) << ","
       << formats::FormatDouble(p.left_nonlinear) << "," << formats::FormatDouble(p.left_linearised) << ","
       << formats::FormatDouble(p.packet_disagreement);
    const double nan = kNaN;
    for (std::size_t k = 0; k < 2; ++k) {
      const bool have = p.statistics.policies.size() == 2;
      const rl::CostStatistics* c = have ? &p.statistics.policies[k] : nullptr;
      for (double v : {c ? c->mean_ci.lower : nan, c ? c->mean_ci.upper : nan, c ? c->summary.median : nan,
                       c ? c->quantile_90 : nan, c ? c->quantile_99 : nan})
        os << "," << formats::FormatDouble(v);
    }
    const rl::PairedStatistics ps = p.statistics.paired.size() == 2 ? p.statistics.paired[0] : rl::PairedStatistics{};
    os << "," << formats::FormatDouble(ps.ratio) << "," << formats::FormatDouble(ps.ratio_ci.lower) << ","
       << formats::FormatDouble(ps.ratio_ci.upper) << "," << formats::FormatDouble(ps.win_rate) << "\n";
  }
  return os.str();
}

std::string StudyFigureData(const std::vector<StudyPoint>& points) {
  std::vector<double> scales;
  for (const StudyPoint& p : points)
    if (std::find(scales.begin(), scales.end(), p.noise_scale) == scales.end()) scales.push_back(p.noise_scale);
  std::ostringstream os;
  for (std::size_t j = 0; j < scales.size(); ++j) {
    std::vector<const StudyPoint*> block;
    for (const StudyPoint& p : points)
      if (p.noise_scale == scales[j]) block.push_back(&p);
    std::stable_sort(block.begin(), block.end(),
                     [](const StudyPoint* x, const StudyPoint* y) { return x->amplitude < y->amplitude; });
    if (j) os << "\n\n";
    for (const StudyPoint* p : block)
      os << formats::FormatDouble(p->amplitude) << "," << formats::FormatDouble(std::abs(p->relative_gap)) << ","
         << formats::FormatDouble(p->rms_error) << "," << formats::FormatDouble(p->max_error) << "\n";
  }
  return os.str();
}

std::string StudyFigureScript(const std::vector<StudyPoint>& points, const std::string& title) {
  // The blocks of fig-linearisation.csv (StudyFigureData) are the noise scales, in this order.
  std::vector<double> scales;
  for (const StudyPoint& p : points)
    if (std::find(scales.begin(), scales.end(), p.noise_scale) == scales.end()) scales.push_back(p.noise_scale);
  // Reference slopes through the smallest amplitude's RMS error of the first noise scale.
  double a0 = 0.0, e0 = 0.0;
  for (const StudyPoint& p : points)
    if (p.noise_scale == scales.front() && p.rms_error > 0 && (a0 == 0.0 || p.amplitude < a0)) {
      a0 = p.amplitude;
      e0 = p.rms_error;
    }
  double amin = INFINITY, amax = 0;
  for (const StudyPoint& p : points)
    if (p.amplitude > 0) amin = std::min(amin, p.amplitude), amax = std::max(amax, p.amplitude);
  // Two equal panels with shared margins; noise scale j has SeriesColour(j) in both, and each
  // thing is keyed once: the noise scales left, the line styles (RMS, max, slopes) right.
  std::ostringstream os;
  os << "set terminal pngcairo size 1200,520 enhanced font 'Sans,10'\nset datafile separator ','\nset grid\n"
     << "set output 'fig-linearisation.png'\nset multiplot title '" << title << "'\n"
     << "set logscale xy\nset format y '10^{%L}'\nset xlabel 'initial-state amplitude a'\nset key left top\n";
  if (amax > amin) os << LogAxisCommands("x", amin, amax) << "set xrange [" << formats::FormatDouble(amin / 1.2) << ":"
                      << formats::FormatDouble(amax * 1.2) << "]\n";
  os << PanelMargins(0, 0, 1, 2, 0.07, 0.98, 0.12, 0.88, 0.08, 0.0);
  os << "set ylabel '|relative cost gap|  |J_{nl} / J_{lin} - 1|'\nset title 'test cost: nonlinear vs linearised'\nplot ";
  for (std::size_t j = 0; j < scales.size(); ++j)
    os << (j ? ", \\\n     " : "") << "'fig-linearisation.csv' index " << j
       << " using 1:($2 > 0 ? $2 : 1/0) with linespoints pt 7 lw 2 lc rgb '" << SeriesColour(j) << "' title 'noise scale "
       << formats::FormatDouble(scales[j]) << "'";
  os << "\n" << PanelMargins(0, 1, 1, 2, 0.07, 0.98, 0.12, 0.88, 0.08, 0.0);
  os << "set ylabel 'trajectory error |x_{nl} - x_{lin}|'\nset title 'trajectory error (solid: RMS, dashed: max)'\nplot ";
  for (std::size_t j = 0; j < scales.size(); ++j)
    os << (j ? ", \\\n     " : "") << "'fig-linearisation.csv' index " << j
       << " using 1:($3 > 0 ? $3 : 1/0) with linespoints pt 7 lw 2 lc rgb '" << SeriesColour(j)
       << "' notitle, \\\n     '' index " << j << " using 1:($4 > 0 ? $4 : 1/0) with linespoints pt 6 dt 2 lc rgb '"
       << SeriesColour(j) << "' notitle";
  os << ", \\\n     NaN with linespoints pt 7 lw 2 lc rgb 'gray30' title 'RMS', \\\n     NaN with linespoints pt 6 dt 2 lc rgb 'gray30' title 'max'";
  if (a0 > 0) {
    os << ", \\\n     " << formats::FormatDouble(e0) << "*(x/" << formats::FormatDouble(a0)
       << ")**2 with lines dt 3 lc rgb 'gray40' title 'slope 2', \\\n     " << formats::FormatDouble(e0) << "*(x/"
       << formats::FormatDouble(a0) << ")**3 with lines dt 4 lc rgb 'black' title 'slope 3'";
  }
  os << "\nunset multiplot\n";
  return os.str();
}

}  // namespace wcs::studies

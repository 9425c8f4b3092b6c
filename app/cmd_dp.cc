// wcs dp: the exact reference. The finite-horizon dynamic-programming optimum of the test cost
// (value at t = 0 and the optimal allocation at every step) for one or two scalar linear plants
// with exact observations, with its numerical error bound (docs/optimality.md).

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>

#include "app/cli_util.h"
#include "app/commands.h"
#include "wcs/common/check.h"
#include "wcs/formats/dp_table.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/dp.h"
#include "wcs/rl/presets.h"

namespace wcs::app {

namespace {

const std::vector<std::string> kDpFiles = {"dp-table.txt", "dp.json"};

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += static_cast<char>(c);
    else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += static_cast<char>(c);
  }
  return out + "\"";
}

// The constant allocations with a closed-form cost that `wcs dp` reports: all power to one plant,
// for each plant, and the equal split.
std::vector<std::vector<double>> Corners(const policy::DpTable& t) {
  std::vector<std::vector<double>> out;
  for (int i = 0; i < t.m(); ++i) {
    std::vector<double> p(t.m(), 0.0);
    p[i] = t.p_max;
    out.push_back(p);
  }
  if (t.m() > 1) out.push_back(std::vector<double>(t.m(), t.p_max / t.m()));
  return out;
}

std::string FixedName(const std::vector<double>& p) {
  std::string s = "fixed:";
  for (std::size_t i = 0; i < p.size(); ++i) s += (i ? "/" : "") + formats::FormatDouble(p[i]);
  return s;
}

std::string OptionsJson(const rl::DpOptions& o) {
  std::ostringstream s;
  s << "{\"nodes\": " << o.nodes << ", \"box\": " << formats::FormatDouble(o.box)
    << ", \"fading_points\": " << o.fading_points << ", \"noise_points\": " << o.noise_points
    << ", \"action_points\": " << o.action_points << "}";
  return s.str();
}

std::string StudyJson(const rl::DpErrorStudy& st, const rl::DpOptions& o, bool bounded, double seconds,
                      double cpu_seconds) {
  const policy::DpTable& t = st.base.table;
  std::ostringstream s;
  s << "{\"scenario\": " << Quoted(t.scenario) << ", \"scenario_hash\": " << Quoted(t.scenario_hash)
    << ", \"horizon\": " << t.horizon << ", \"plants\": " << t.m() << ", \"value\": " << formats::FormatDouble(st.base.value)
    << ", \"error_bound\": " << (bounded ? formats::FormatDouble(st.bound) : "null")
    << ", \"options\": " << OptionsJson(o) << ", \"refinements\": [";
  for (std::size_t k = 0; k < st.refinements.size(); ++k) {
    const rl::DpRefinement& r = st.refinements[k];
    s << (k ? ", " : "") << "{\"what\": " << Quoted(r.what) << ", \"options\": " << OptionsJson(r.options)
      << ", \"value\": " << formats::FormatDouble(r.value) << ", \"delta\": " << formats::FormatDouble(r.delta)
      << ", \"seconds\": " << formats::FormatDouble(r.seconds) << "}";
  }
  s << "], \"constant_allocations\": [";
  const std::vector<std::vector<double>> corners = Corners(t);
  for (std::size_t k = 0; k < corners.size(); ++k) {
    s << (k ? ", " : "") << "{\"policy\": " << Quoted(FixedName(corners[k])) << ", \"cost\": "
      << formats::FormatDouble(rl::ConstantAllocationCost(t.plants, corners[k], t.horizon)) << "}";
  }
  s << "], \"monotonicity_violations\": " << st.base.monotonicity_violations
    << ", \"seconds\": " << formats::FormatDouble(seconds) << ", \"cpu_seconds\": " << formats::FormatDouble(cpu_seconds)
    << "}";
  return s.str();
}

// One plant over Gauss-Markov fading (rl::GaussMarkovCost): the optimal allocation is the whole
// budget at every step (with one plant, more power never loses a packet that less power delivers,
// and a delivered packet never raises the cost-to-go: 0 violations in the grid program for dp1),
// so J* is the cost of that allocation, computed on a grid of the fading.
int RunDpGaussMarkov(const rl::System& system, const std::vector<policy::DpPlant>& plants, double rho, int T,
                     const rl::GaussMarkovOptions& g, bool bounded, const std::optional<std::string>& out_dir, bool force,
                     bool as_json) {
  std::optional<formats::OutputDirectory> out;
  if (out_dir) {
    formats::CheckOutputDirectory(*out_dir, kDpFiles, force);
    out.emplace(*out_dir, /*staged=*/true);
  }
  const double P = system.spec().p_max;
  WCS_REQUIRE(std::abs(plants[0].a_closed) <= std::abs(plants[0].a_open),
              system.spec().name << ": plants[0]: expected a loop that closing does not make worse, |A - BK| <= |A| "
                                    "(then the whole budget is optimal), got A = " << plants[0].a_open << ", A - BK = "
                                 << plants[0].a_closed);
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  rl::GaussMarkovStudy st;
  if (bounded) st = rl::GaussMarkovCostWithErrorBound(plants[0], rho, P, T, g);
  else st.value = rl::GaussMarkovCost(plants[0], rho, P, T, g);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double iid = rl::ConstantAllocationCost(plants, {P}, T);
  std::ostringstream s;
  s << "{\"scenario\": " << Quoted(system.spec().name) << ", \"scenario_hash\": " << Quoted(formats::ScenarioHash(system.spec()))
    << ", \"horizon\": " << T << ", \"plants\": 1, \"fading\": \"gauss-markov\", \"correlation\": " << formats::FormatDouble(rho)
    << ", \"optimal_policy\": \"equal\", \"value\": " << formats::FormatDouble(st.value)
    << ", \"error_bound\": " << (bounded ? formats::FormatDouble(st.bound) : "null") << ", \"options\": {\"nodes\": " << g.nodes
    << ", \"u_max\": " << formats::FormatDouble(g.u_max) << ", \"quadrature\": " << g.quadrature << "}, \"refinements\": [";
  for (std::size_t k = 0; k < st.refinements.size(); ++k) {
    const rl::DpRefinement& r = st.refinements[k];
    s << (k ? ", " : "") << "{\"what\": " << Quoted(r.what) << ", \"value\": " << formats::FormatDouble(r.value)
      << ", \"delta\": " << formats::FormatDouble(r.delta) << ", \"seconds\": " << formats::FormatDouble(r.seconds) << "}";
  }
  s << "], \"iid_value\": " << formats::FormatDouble(iid) << ", \"seconds\": " << formats::FormatDouble(seconds)
    << ", \"cpu_seconds\": " << formats::FormatDouble(cpu_seconds) << "}";
  const std::string json = s.str();
  if (out) {
    formats::WriteFileAtomic(out->path() + "/dp.json", json + "\n");
    out->Commit();
  }
  if (as_json) {
    std::cout << json << "\n";
    return 0;
  }
  std::printf("scenario %s: 1 plant, Gauss-Markov fading (rho = %g), horizon %d, power budget %g\n", system.spec().name.c_str(),
              rho, T, P);
  std::printf("optimal allocation: the whole budget at every step (one plant; --policy equal)\n");
  std::printf("optimal expected test cost J* = %.6f", st.value);
  if (bounded) std::printf(" +- %.3g (error bound)\n", st.bound);
  else std::printf(" (no error bound: --no-error-bound)\n");
  std::printf("grid of lambda h: %d nodes on [0, %g], %d x %d Gauss-Hermite nodes for the innovation\n", g.nodes, g.u_max,
              g.quadrature, g.quadrature);
  for (const rl::DpRefinement& r : st.refinements)
    std::printf("  %-62s J = %.6f  (%+.3g, %.2f s)\n", r.what.c_str(), r.value, r.delta, r.seconds);
  std::printf("i.i.d. fading with the same marginal (closed form): J = %.6f\n", iid);
  std::printf("wall time %.2f s, CPU time %.2f s\n", seconds, cpu_seconds);
  if (out) std::printf("result written to %s/dp.json (no table: the optimal policy is equal)\n", out_dir->c_str());
  return 0;
}

}  // namespace

int RunDp(const Args& args) {
  po::options_description options("options");
  std::string scenario_path, out_dir;
  long long horizon = -1;
  rl::DpOptions o;
  options.add_options()
      ("scenario", po::value(&scenario_path)->required(), "scenario file (YAML): 1 or 2 scalar linear plants, exact observations")
      ("horizon", po::value(&horizon), "steps T [default: the scenario's test.horizon]")
      ("nodes", po::value(&o.nodes)->default_value(o.nodes), "state grid nodes per plant")
      ("box", po::value(&o.box)->default_value(o.box), "grid half-width per plant, in units of sqrt(max(W, S0))")
      ("fading-points", po::value(&o.fading_points)->default_value(o.fading_points), "fading bins per plant (3 Gauss-Legendre nodes each)")
      ("noise-points", po::value(&o.noise_points)->default_value(o.noise_points), "Gauss-Hermite nodes per plant (process noise, x_0)")
      ("action-points", po::value(&o.action_points)->default_value(o.action_points), "grid of the power split (then a parabolic step)")
      ("threads", po::value(&o.threads)->default_value(o.threads), "worker threads (results do not depend on it)")
      ("no-error-bound", "skip the refinement runs (about 12 times the base run's time): no error bound")
      ("out", po::value(&out_dir), "write dp-table.txt (the policy's table, --policy dp:DIR/dp-table.txt) and dp.json here")
      ("json", "print the result as one JSON object")
      ("force", "overwrite the results of an earlier run in --out");
  std::vector<std::string> overrides;
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("scenario", 1);
  po::variables_map vm;
  if (!ParseCommandLine("dp", "SCENARIO [--horizon T] [--nodes N] [--box X] [--fading-points N] [--noise-points N] [--action-points K] [--threads K] [--out DIR] [--json] [--set KEY.PATH=VALUE ...]",
                        args, options, positional, vm))
    return 0;
  WCS_REQUIRE(!vm.count("horizon") || (horizon >= 1 && horizon <= 100000), "--horizon must be in [1, 100000], got " << horizon);
  WCS_REQUIRE(o.nodes >= 4 && o.nodes <= 1000, "--nodes must be in [4, 1000], got " << o.nodes);
  WCS_REQUIRE(std::isfinite(o.box) && o.box > 1 && o.box <= 1e12, "--box must be in (1, 1e12], got " << o.box);
  WCS_REQUIRE(o.fading_points >= 2 && o.fading_points <= 2000, "--fading-points must be in [2, 2000], got " << o.fading_points);
  WCS_REQUIRE(o.noise_points >= 1 && o.noise_points <= 100, "--noise-points must be in [1, 100], got " << o.noise_points);
  WCS_REQUIRE(o.action_points >= 3 && o.action_points <= 50000, "--action-points must be in [3, 50000], got " << o.action_points);
  WCS_REQUIRE(o.threads >= 1 && o.threads <= 1024, "--threads must be in [1, 1024], got " << o.threads);

  formats::LoadedScenario scenario = formats::LoadScenario(scenario_path, overrides);
  formats::ParseLearner(scenario, rl::TunedLearner(), /*apply=*/false);
  const rl::System system = formats::BuildSystem(scenario);
  const std::vector<policy::DpPlant> plants = rl::DpPlants(system, scenario_path);  // refused before any work
  const int T = vm.count("horizon") ? static_cast<int>(horizon) : system.spec().test_horizon;
  bool gauss_markov = false;
  const double rho = rl::DpFadingCorrelation(system, &gauss_markov);
  if (gauss_markov) {
    for (const char* flag : {"box", "fading-points", "action-points"})
      WCS_REQUIRE(vm[flag].defaulted(), "--" << flag << ": not used with Gauss-Markov fading (one plant: the optimal "
                                                       "allocation is the whole budget, and the cost is computed on a "
                                                       "grid of the fading; --nodes and --noise-points size it)");
    rl::GaussMarkovOptions g;
    if (!vm["nodes"].defaulted()) g.nodes = o.nodes;
    if (!vm["noise-points"].defaulted()) g.quadrature = o.noise_points;
    return RunDpGaussMarkov(system, plants, rho, T, g, vm.count("no-error-bound") == 0,
                            vm.count("out") ? std::optional<std::string>(out_dir) : std::nullopt, vm.count("force") > 0,
                            vm.count("json") > 0);
  }
  if (vm.count("out")) formats::CheckOutputDirectory(out_dir, kDpFiles, vm.count("force") > 0);
  std::optional<formats::OutputDirectory> out;
  if (vm.count("out")) out.emplace(out_dir, /*staged=*/true);

  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  const bool bounded = vm.count("no-error-bound") == 0;
  rl::DpErrorStudy st;
  if (bounded) st = rl::SolveDpWithErrorBound(system, T, o, scenario_path);
  else st.base = rl::SolveDp(system, T, o, scenario_path);
  st.base.table.scenario_hash = formats::ScenarioHash(system.spec());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const std::string json = StudyJson(st, o, bounded, seconds, cpu_seconds);
  if (out) {
    formats::WriteFileAtomic(out->path() + "/dp-table.txt", formats::DpTableText(st.base.table));
    formats::WriteFileAtomic(out->path() + "/dp.json", json + "\n");
    out->Commit();
  }
  if (vm.count("json")) {
    std::cout << json << "\n";
    return 0;
  }
  std::printf("scenario %s: %d plant%s, horizon %d, power budget %g\n", system.spec().name.c_str(), system.m(),
              system.m() == 1 ? "" : "s", T, system.spec().p_max);
  std::printf("optimal expected test cost J* = %.6f", st.base.value);
  if (bounded) std::printf(" +- %.3g (error bound)\n", st.bound);
  else std::printf(" (no error bound: --no-error-bound)\n");
  std::printf("grid %d nodes per plant, box %g scales, %d fading bins (x3 nodes), %d Gauss-Hermite nodes, %d action points: %.1f s\n",
              o.nodes, o.box, o.fading_points, o.noise_points, o.action_points, st.base.seconds);
  for (const rl::DpRefinement& r : st.refinements)
    std::printf("  %-62s J = %.6f  (%+.3g, %.1f s)\n", r.what.c_str(), r.value, r.delta, r.seconds);
  std::printf("closed-form expected cost of constant allocations (control variates for a Monte Carlo check):\n");
  for (const std::vector<double>& p : Corners(st.base.table))
    std::printf("  %-20s J = %.6f\n", FixedName(p).c_str(), rl::ConstantAllocationCost(st.base.table.plants, p, T));
  std::printf("nodes where closing a loop raised the cost-to-go: %lld (0: spending the whole budget is optimal)\n",
              st.base.monotonicity_violations);
  std::printf("wall time %.1f s, CPU time %.1f s (all threads)\n", seconds, cpu_seconds);
  if (out) std::printf("table written to %s/dp-table.txt (use: --policy dp:%s/dp-table.txt)\n", out_dir.c_str(), out_dir.c_str());
  return 0;
}

}  // namespace wcs::app

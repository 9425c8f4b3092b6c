#include "wcs/formats/results.h"

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "formats/json.h"
#include "wcs/formats/output.h"

namespace wcs::formats {

std::string EvaluationCsv(const rl::Evaluation& ev) {
  std::ostringstream os;
  os << "episode,policy,cost,discounted_cost,diverged\n";
  for (int e = 0; e < ev.options.episodes; ++e)
    for (const auto& pe : ev.policies)
      os << ev.options.first_episode + e << "," << pe.name << "," << FormatDouble(pe.result.cost[e]) << ","
         << FormatDouble(pe.result.discounted_cost[e]) << "," << static_cast<int>(pe.result.diverged[e]) << "\n";
  return os.str();
}

std::string EvaluationJson(const rl::Evaluation& ev, const std::string& ratio_to) {
  const rl::PolicyEvaluation* ref = ev.Find(ratio_to);
  Json j;
  j["episodes"] = ev.options.episodes;
  j["horizon"] = ev.options.horizon;
  j["seed"] = ev.options.seed;
  j["compared"] = ev.policies.front().name;
  j["ratio_to"] = ratio_to;
  Json policies = Json::array();
  for (std::size_t k = 0; k < ev.policies.size(); ++k) {
    const auto& s = ev.policies[k].summary;
    Json p;
    p["policy"] = ev.policies[k].name;
    p["mean"] = JsonValue(s.mean);
    p["std_error"] = JsonValue(s.std_error);
    p["median"] = JsonValue(s.median);
    p["std_dev"] = JsonValue(s.std_dev);
    p["diverged"] = s.diverged;
    p["finite_episodes"] = s.episodes - s.diverged;
    if (ref) p["ratio"] = JsonValue(s.mean / ref->summary.mean);
    p["win_rate_of_" + ev.policies.front().name] = JsonValue(ev.wins[k]);
    policies.push_back(std::move(p));
  }
  j["policies"] = std::move(policies);
  return j.dump();
}

std::string EvaluationTable(const rl::Evaluation& ev, const std::string& ratio_to) {
  const rl::PolicyEvaluation* ref = ev.Find(ratio_to);
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "%-16s %13s %11s %13s %10s %12s %9s\n", "policy", "mean cost", "std error", "median",
                ("/" + ratio_to).substr(0, 10).c_str(), ("wins of " + ev.policies.front().name).substr(0, 12).c_str(),
                "diverged");
  os << line;
  for (std::size_t j = 0; j < ev.policies.size(); ++j) {
    const auto& s = ev.policies[j].summary;
    std::snprintf(line, sizeof line, "%-16s %13.2f %11.2f %13.2f %10.3f %12.3f %9d\n", ev.policies[j].name.c_str(), s.mean,
                  s.std_error, s.median, ref ? s.mean / ref->summary.mean : NAN, ev.wins[j], s.diverged);
    os << line;
  }
  return os.str();
}


namespace {

Json SummaryJson(const std::string& policy, const rl::SimulationOptions& o, const rl::CostSummary& s) {
  Json j;
  j["policy"] = policy;
  j["episodes"] = o.episodes;
  j["horizon"] = o.horizon;
  j["seed"] = o.seed;
  j["mean"] = JsonValue(s.mean);
  j["std_error"] = JsonValue(s.std_error);
  j["median"] = JsonValue(s.median);
  j["std_dev"] = JsonValue(s.std_dev);
  j["diverged"] = s.diverged;
  return j;
}

}  // namespace

std::string SimulationJson(const rl::Evaluation& ev) {
  if (ev.policies.size() == 1) return SummaryJson(ev.policies[0].name, ev.options, ev.policies[0].summary).dump();
  Json all = Json::array();
  for (const rl::PolicyEvaluation& pe : ev.policies) all.push_back(SummaryJson(pe.name, ev.options, pe.summary));
  return all.dump();
}

std::string SimulationTable(const rl::System& system, const rl::Evaluation& ev) {
  const rl::SimulationOptions& so = ev.options;
  char line[512];
  std::ostringstream os;
  std::snprintf(line, sizeof line, "scenario %s: %d plants, %s dynamics, p_max = %g; %d episodes x %d steps, seed %llu\n",
                system.spec().name.c_str(), system.m(), rl::ToString(system.spec().dynamics), system.spec().p_max,
                so.episodes, so.horizon, static_cast<unsigned long long>(so.seed));
  os << line;
  std::snprintf(line, sizeof line, "%-16s %14s %12s %14s %9s\n", "policy", "mean cost", "std error", "median", "diverged");
  os << line;
  for (const rl::PolicyEvaluation& pe : ev.policies) {
    const rl::CostSummary& s = pe.summary;
    std::snprintf(line, sizeof line, "%-16s %14.2f %12.2f %14.2f %9d\n", pe.name.c_str(), s.mean, s.std_error, s.median,
                  s.diverged);
    os << line;
  }
  return os.str();
}

std::string CostsCsv(const rl::Evaluation& ev) {
  std::ostringstream costs;
  costs << "episode";
  for (const auto& pe : ev.policies) costs << "," << pe.name << ".cost," << pe.name << ".discounted_cost," << pe.name << ".diverged";
  costs << "\n";
  for (int e = 0; e < ev.options.episodes; ++e) {
    costs << ev.options.first_episode + e;
    for (const auto& pe : ev.policies)
      costs << "," << FormatDouble(pe.result.cost[e]) << "," << FormatDouble(pe.result.discounted_cost[e]) << ","
            << static_cast<int>(pe.result.diverged[e]);
    costs << "\n";
  }
  return costs.str();
}

// Wide CSV of one episode: one row per step k = 0..T; for every plant its state (and observed
// state) components, fading, observed fading, power, packet outcome and applied input. The row of
// k = T holds the final state only.
std::string TrajectoryCsv(const rl::System& system, const rl::Trajectory& tr) {
  std::ostringstream os;
  os << "step,time";
  for (const rl::PlantModel& pm : system.plants()) {
    for (int j = 0; j < pm.n; ++j) os << "," << pm.name << ".x" << j;
    for (int j = 0; j < pm.n; ++j) os << "," << pm.name << ".x_obs" << j;
    os << "," << pm.name << ".h," << pm.name << ".h_obs," << pm.name << ".p," << pm.name << ".success";
    for (int j = 0; j < pm.q; ++j) os << "," << pm.name << ".u" << j;
  }
  os << ",stage_cost\n";
  const int T = static_cast<int>(tr.p.cols());
  for (int k = 0; k <= T; ++k) {
    os << k << "," << FormatDouble(k * system.spec().sample_period);
    const bool full = k < T;
    for (int i = 0; i < system.m(); ++i) {
      const rl::PlantModel& pm = system.plants()[i];
      for (int j = 0; j < pm.n; ++j) os << "," << FormatDouble(tr.x(pm.offset + j, k));
      for (int j = 0; j < pm.n; ++j) os << "," << (full ? FormatDouble(tr.x_obs(pm.offset + j, k)) : "");
      if (full) {
        os << "," << FormatDouble(tr.h(i, k)) << "," << FormatDouble(tr.h_obs(i, k)) << ","
           << FormatDouble(tr.p(i, k)) << "," << static_cast<int>(tr.success(i, k));
      } else {
        os << ",,,,";
      }
      for (int j = 0; j < pm.q; ++j) os << "," << (full ? FormatDouble(tr.u(pm.input_offset + j, k)) : "");
    }
    // stage_cost on row k is r_k (cost of the state x_k reached after step k-1); empty at k = 0.
    os << "," << (k > 0 ? FormatDouble(tr.stage_cost[k - 1]) : "") << "\n";
  }
  return os.str();
}


std::string DiscretisationJson(const rl::System& system) {
  Json j;
  j["sample_period"] = JsonValue(system.spec().sample_period);
  Json plants = Json::array();
  for (const rl::PlantModel& pm : system.plants()) {
    Json p;
    p["name"] = pm.name;
    p["model"] = pm.plant->model();
    p["x_star"] = JsonArray(pm.x_op);
    p["u_star"] = JsonArray(pm.u_op);
    p["Ac"] = JsonMatrix(pm.linearisation.Ac);
    p["Bc"] = JsonMatrix(pm.linearisation.Bc);
    p["A"] = JsonMatrix(pm.discretisation.A);
    p["B"] = JsonMatrix(pm.discretisation.B);
    p["K"] = JsonMatrix(pm.K);
    plants.push_back(std::move(p));
  }
  j["plants"] = std::move(plants);
  return j.dump() + "\n";
}

namespace {

void PrintMatrix(std::ostream& os, const char* label, const Eigen::MatrixXd& M) {
  const Eigen::IOFormat fmt(10, 0, ", ", "\n", "      [", "]");
  os << "    " << label << " (" << M.rows() << "x" << M.cols() << "):\n" << M.format(fmt) << "\n";
}

}  // namespace

std::string DiscretisationText(const rl::System& system) {
  std::ostringstream os;
  os << "scenario " << system.spec().name << ": " << system.m() << " plants, Ts = " << system.spec().sample_period << " s\n"
     << "x+ - x* = A (x - x*) + B (u - u*),  u = u* - K (x - x*)\n";
  for (const rl::PlantModel& pm : system.plants()) {
    os << "\n  " << pm.name << " (" << pm.plant->model() << ", n = " << pm.n << ", q = " << pm.q
       << (pm.plant->is_linear() ? "" : pm.linearisation.analytic ? ", analytic linearisation" : ", numerical linearisation")
       << ")\n";
    PrintMatrix(os, "Ac", pm.linearisation.Ac);
    PrintMatrix(os, "Bc", pm.linearisation.Bc);
    PrintMatrix(os, "A", pm.discretisation.A);
    PrintMatrix(os, "B", pm.discretisation.B);
    PrintMatrix(os, "K", pm.K);
  }
  return os.str();
}

}  // namespace wcs::formats

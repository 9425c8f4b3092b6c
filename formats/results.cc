#include "wcs/formats/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <set>
#include <sstream>

#include "formats/json.h"
#include "wcs/formats/output.h"
#include "wcs/plants/expression_plant.h"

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

namespace {

// The statistics of an evaluation: its own when computed for its policies (EvaluatePolicies),
// else computed here (an Evaluation assembled by hand).
rl::Statistics StatisticsOf(const rl::Evaluation& ev) {
  if (ev.statistics.policies.size() == ev.policies.size()) return ev.statistics;
  std::vector<std::string> names;
  for (const auto& pe : ev.policies) names.push_back(pe.name);
  rl::StatisticsOptions o;
  o.seed = ev.options.seed;
  return rl::EvaluationStatistics(ev, rl::ReferenceIndex(names, ""), o);
}

Json IntervalJson(const rl::Interval& i) { return Json::array({JsonValue(i.lower), JsonValue(i.upper)}); }

Json IntervalMethodJson(const rl::Statistics& st, const std::string& reference) {
  Json j;
  j["method"] = rl::ToString(st.options.method);
  j["level"] = st.options.level;
  j["resamples"] = st.options.resamples;
  j["seed"] = st.options.seed;
  j["reference"] = reference;
  return j;
}

// The heavy-tail statistics, the paired comparison and the per-plant breakdown of policy k,
// added to p.
void AddStatistics(const rl::Evaluation& ev, const rl::Statistics& st, std::size_t k, Json& p) {
  const rl::CostStatistics& c = st.policies[k];
  p["mean_ci"] = IntervalJson(c.mean_ci);
  p["quantile_90"] = JsonValue(c.quantile_90);
  p["quantile_99"] = JsonValue(c.quantile_99);
  p["mean_log_cost"] = JsonValue(c.mean_log);
  p["worst_1pct_share"] = JsonValue(c.worst_1pct_share);
  const rl::PairedStatistics& ps = st.paired[k];
  Json paired;
  paired["reference"] = ev.policies[static_cast<std::size_t>(st.reference)].name;
  paired["pairs"] = ps.pairs;
  paired["difference"] = JsonValue(ps.difference);
  paired["difference_ci"] = IntervalJson(ps.difference_ci);
  paired["ratio"] = JsonValue(ps.ratio);
  paired["ratio_ci"] = IntervalJson(ps.ratio_ci);
  paired["win_rate"] = JsonValue(ps.win_rate);
  p["paired"] = std::move(paired);
  if (ev.policies[k].result.plants) p["plants"] = Json::parse(PlantBreakdownJson(ev, k));
  if (const auto& sat = ev.policies[k].result.saturation) {  // only for scenarios with input_limits
    Json j;
    j["clipped"] = sat->clipped;
    j["applied"] = sat->applied;
    j["fraction"] = JsonValue(sat->fraction());
    p["saturation"] = std::move(j);
  }
}

}  // namespace

std::string PlantBreakdownJson(const rl::Evaluation& ev, std::size_t k) {
  Json plants = Json::array();
  const auto& pb = ev.policies[k].result.plants;
  if (!pb) return plants.dump();
  for (Eigen::Index i = 0; i < pb->cost.size(); ++i) {
    Json j;
    j["plant"] = i < static_cast<Eigen::Index>(ev.plant_names.size()) ? ev.plant_names[i] : "plant" + std::to_string(i);
    j["mean_cost"] = JsonValue(pb->cost[i]);
    j["delivered"] = JsonValue(pb->delivered[i]);
    j["power"] = JsonValue(pb->power[i]);
    j["diverged"] = pb->diverged[i];
    plants.push_back(std::move(j));
  }
  return plants.dump();
}

std::string EvaluationJson(const rl::Evaluation& ev, const std::string& ratio_to) {
  const rl::PolicyEvaluation* ref = ev.Find(ratio_to);
  const rl::Statistics st = StatisticsOf(ev);
  Json j;
  j["episodes"] = ev.options.episodes;
  j["horizon"] = ev.options.horizon;
  j["seed"] = ev.options.seed;
  j["compared"] = ev.policies.front().name;
  j["ratio_to"] = ratio_to;
  j["interval"] = IntervalMethodJson(st, ev.policies[static_cast<std::size_t>(st.reference)].name);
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
    AddStatistics(ev, st, k, p);
    policies.push_back(std::move(p));
  }
  j["policies"] = std::move(policies);
  return j.dump();
}

namespace {

// A table whose columns are as wide as their widest cell, header included: no header is cut.
// The first column is left-aligned, the others right-aligned.
class Table {
 public:
  explicit Table(std::vector<std::string> header) : rows_{std::move(header)} {}
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  std::string str() const {
    std::vector<std::size_t> w(rows_[0].size(), 0);
    for (const auto& r : rows_)
      for (std::size_t c = 0; c < r.size() && c < w.size(); ++c) w[c] = std::max(w[c], r[c].size());
    std::ostringstream os;
    for (const auto& r : rows_) {
      for (std::size_t c = 0; c < w.size(); ++c) {
        const std::string cell = c < r.size() ? r[c] : "";
        if (c == 0) os << cell << std::string(w[c] - cell.size(), ' ');
        else os << "  " << std::string(w[c] - cell.size(), ' ') << cell;
      }
      os << "\n";
    }
    return os.str();
  }

 private:
  std::vector<std::vector<std::string>> rows_;
};

std::string Fixed(double v, int digits) {
  if (std::isnan(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string IntervalText(const rl::Interval& i, int digits) {
  if (std::isnan(i.lower) || std::isnan(i.upper)) return "-";
  return "[" + Fixed(i.lower, digits) + ", " + Fixed(i.upper, digits) + "]";
}

// Scenarios with input_limits: one line with every policy's share of clipped inputs.
std::string SaturationNote(const rl::Evaluation& ev) {
  std::ostringstream os;
  for (const auto& pe : ev.policies) {
    if (!pe.result.saturation) return "";
    const rl::SaturationCount& s = *pe.result.saturation;
    os << (os.tellp() == 0 ? "inputs clipped by input_limits: " : "; ") << pe.name << " " << Fixed(100 * s.fraction(), 2)
       << "% (" << s.clipped << " of " << s.applied << ")";
  }
  os << "\n";
  return os.str();
}

std::string LevelText(const rl::Statistics& st) { return Fixed(100 * st.options.level, 0) + "%"; }

// The footnote under every statistics table: how the intervals were computed.
std::string IntervalNote(const rl::Evaluation& ev, const rl::Statistics& st) {
  std::ostringstream os;
  os << LevelText(st) << " intervals: " << rl::ToString(st.options.method) << ", " << st.options.resamples
     << " resamples of the episodes; paired against " << ev.policies[static_cast<std::size_t>(st.reference)].name
     << " on common random numbers\n";
  return os.str();
}

}  // namespace

std::string EvaluationTable(const rl::Evaluation& ev, const std::string& ratio_to) {
  const rl::PolicyEvaluation* ref = ev.Find(ratio_to);
  const rl::Statistics st = StatisticsOf(ev);
  const std::string& reference = ev.policies[static_cast<std::size_t>(st.reference)].name;
  const std::string level = LevelText(st);
  Table t({"policy", "mean cost", level + " CI of mean", "std error", "median", "99% quantile", "worst 1% share",
           "/" + ratio_to, "paired /" + reference + " (" + level + " CI)", "wins of " + ev.policies.front().name,
           "diverged"});
  for (std::size_t j = 0; j < ev.policies.size(); ++j) {
    const auto& s = ev.policies[j].summary;
    const rl::CostStatistics& c = st.policies[j];
    const rl::PairedStatistics& p = st.paired[j];
    t.Add({ev.policies[j].name, Fixed(s.mean, 2), IntervalText(c.mean_ci, 2), Fixed(s.std_error, 2), Fixed(s.median, 2),
           Fixed(c.quantile_99, 2), Fixed(c.worst_1pct_share, 3), ref ? Fixed(s.mean / ref->summary.mean, 3) : "-",
           Fixed(p.ratio, 3) + " " + IntervalText(p.ratio_ci, 3), Fixed(ev.wins[j], 3), std::to_string(s.diverged)});
  }
  return t.str() + SaturationNote(ev) + IntervalNote(ev, st);
}

std::string PairedTable(const rl::Evaluation& ev) {
  const rl::Statistics st = StatisticsOf(ev);
  const std::string level = LevelText(st);
  const std::string& reference = ev.policies[static_cast<std::size_t>(st.reference)].name;
  Table t({"policy", "ratio of means /" + reference, level + " CI", "mean difference", level + " CI ",
           "win rate vs " + reference, "pairs"});
  for (std::size_t j = 0; j < ev.policies.size(); ++j) {
    const rl::PairedStatistics& p = st.paired[j];
    t.Add({ev.policies[j].name, Fixed(p.ratio, 4), IntervalText(p.ratio_ci, 4), Fixed(p.difference, 2),
           IntervalText(p.difference_ci, 2), Fixed(p.win_rate, 3), std::to_string(p.pairs)});
  }
  return t.str();
}

std::string PlantBreakdownTable(const rl::Evaluation& ev) {
  std::vector<std::string> header = {"plant"};
  for (const auto& pe : ev.policies) {
    if (!pe.result.plants) return "";
    header.push_back(pe.name + " cost");
  }
  for (const auto& pe : ev.policies) header.push_back(pe.name + " delivered");
  for (const auto& pe : ev.policies) header.push_back(pe.name + " power");
  for (const auto& pe : ev.policies) header.push_back(pe.name + " diverged");
  Table t(header);
  const Eigen::Index m = ev.policies.front().result.plants->cost.size();
  for (Eigen::Index i = 0; i < m; ++i) {
    std::vector<std::string> row = {i < static_cast<Eigen::Index>(ev.plant_names.size()) ? ev.plant_names[i]
                                                                                        : "plant" + std::to_string(i)};
    for (const auto& pe : ev.policies) row.push_back(Fixed(pe.result.plants->cost[i], 2));
    for (const auto& pe : ev.policies) row.push_back(Fixed(pe.result.plants->delivered[i], 3));
    for (const auto& pe : ev.policies) row.push_back(Fixed(pe.result.plants->power[i], 3));
    for (const auto& pe : ev.policies) row.push_back(std::to_string(pe.result.plants->diverged[i]));
    t.Add(std::move(row));
  }
  return t.str();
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
  const rl::Statistics st = StatisticsOf(ev);
  Json j;
  j["episodes"] = ev.options.episodes;
  j["horizon"] = ev.options.horizon;
  j["seed"] = ev.options.seed;
  j["interval"] = IntervalMethodJson(st, ev.policies[static_cast<std::size_t>(st.reference)].name);
  Json all = Json::array();
  for (std::size_t k = 0; k < ev.policies.size(); ++k) {
    Json p = SummaryJson(ev.policies[k].name, ev.options, ev.policies[k].summary);
    AddStatistics(ev, st, k, p);
    all.push_back(std::move(p));
  }
  j["policies"] = std::move(all);
  return j.dump();
}

std::string SimulationTable(const rl::System& system, const rl::Evaluation& ev) {
  const rl::SimulationOptions& so = ev.options;
  const rl::Statistics st = StatisticsOf(ev);
  char line[512];
  std::ostringstream os;
  std::snprintf(line, sizeof line, "scenario %s: %d plants, %s dynamics, p_max = %g; %d episodes x %d steps, seed %llu\n",
                system.spec().name.c_str(), system.m(), rl::ToString(system.spec().dynamics), system.spec().p_max,
                so.episodes, so.horizon, static_cast<unsigned long long>(so.seed));
  os << line;
  const std::string level = LevelText(st);
  Table t({"policy", "mean cost", level + " CI of mean", "std error", "median", "90% quantile", "99% quantile",
           "mean log cost", "worst 1% share", "diverged"});
  for (std::size_t k = 0; k < ev.policies.size(); ++k) {
    const rl::CostSummary& s = ev.policies[k].summary;
    const rl::CostStatistics& c = st.policies[k];
    t.Add({ev.policies[k].name, Fixed(s.mean, 2), IntervalText(c.mean_ci, 2), Fixed(s.std_error, 2), Fixed(s.median, 2),
           Fixed(c.quantile_90, 2), Fixed(c.quantile_99, 2), Fixed(c.mean_log, 3), Fixed(c.worst_1pct_share, 3),
           std::to_string(s.diverged)});
  }
  os << t.str();
  if (ev.policies.size() > 1) os << PairedTable(ev);
  os << SaturationNote(ev) << IntervalNote(ev, st);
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

namespace {

// The trajectory columns of a plant's states, observed states and inputs: an expression plant's
// names from its states: and inputs: (x_obs as NAME_obs), x0.., x_obs0.., u0.. otherwise and when
// a name would repeat another column of the plant.
struct PlantNames {
  std::vector<std::string> states, observed, inputs;
};

PlantNames NamesOf(const rl::PlantModel& pm) {
  PlantNames n;
  for (int j = 0; j < pm.n; ++j) {
    n.states.push_back("x" + std::to_string(j));
    n.observed.push_back("x_obs" + std::to_string(j));
  }
  for (int j = 0; j < pm.q; ++j) n.inputs.push_back("u" + std::to_string(j));
  const auto* ex = dynamic_cast<const plants::ExpressionPlant*>(pm.plant.get());
  if (!ex) return n;
  PlantNames named;
  std::set<std::string> seen = {"h", "h_obs", "p", "success"};
  bool unique = true;
  auto add = [&](std::vector<std::string>& to, const std::string& name) {
    unique = unique && seen.insert(name).second;
    to.push_back(name);
  };
  for (const std::string& s : ex->expressions().states) add(named.states, s);
  for (const std::string& s : ex->expressions().states) add(named.observed, s + "_obs");
  for (const std::string& u : ex->expressions().inputs) add(named.inputs, u);
  return unique ? named : n;
}

}  // namespace

std::vector<std::string> TrajectoryStateColumns(const rl::PlantModel& pm) {
  std::vector<std::string> out;
  for (const std::string& s : NamesOf(pm).states) out.push_back(pm.name + "." + s);
  return out;
}

std::string TrajectoryCsvHeader(const rl::System& system) {
  std::ostringstream os;
  os << "episode,step,time";
  for (const rl::PlantModel& pm : system.plants()) {
    const PlantNames names = NamesOf(pm);
    for (int j = 0; j < pm.n; ++j) os << "," << pm.name << "." << names.states[j];
    for (int j = 0; j < pm.n; ++j) os << "," << pm.name << "." << names.observed[j];
    os << "," << pm.name << ".h," << pm.name << ".h_obs," << pm.name << ".p," << pm.name << ".success";
    for (int j = 0; j < pm.q; ++j) os << "," << pm.name << "." << names.inputs[j];
  }
  os << ",stage_cost\n";
  return os.str();
}

// One row per step k = 0..T; for every plant its state (and observed state) components, fading,
// observed fading, power, packet outcome and applied input. The row of k = T holds the final
// state only.
std::string TrajectoryCsvRows(const rl::System& system, const rl::Trajectory& tr, std::uint64_t episode) {
  std::ostringstream os;
  const int T = static_cast<int>(tr.p.cols());
  for (int k = 0; k <= T; ++k) {
    os << episode << "," << k << "," << FormatDouble(k * system.spec().sample_period);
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

std::string TrajectoryCsv(const rl::System& system, const rl::Trajectory& tr, std::uint64_t episode) {
  return TrajectoryCsvHeader(system) + TrajectoryCsvRows(system, tr, episode);
}

std::string DiscretisationJson(const rl::System& system) {
  Json j;
  j["sample_period"] = JsonValue(system.spec().sample_period);
  Json plants = Json::array();
  for (const rl::PlantModel& pm : system.plants()) {
    Json p;
    p["name"] = pm.name;
    p["model"] = pm.plant->model();
    const PlantNames names = NamesOf(pm);
    p["states"] = names.states;
    p["inputs"] = names.inputs;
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

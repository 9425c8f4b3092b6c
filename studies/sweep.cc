#include "wcs/studies/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "wcs/common/check.h"
#include "wcs/common/hash.h"
#include "wcs/common/simd.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/output.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/presets.h"
#include "wcs/studies/figures.h"
#include "wcs/studies/report.h"
#include "wcs/studies/training.h"
#include "wcs/version.h"

namespace wcs::studies {

namespace {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Small helpers

bool Exists(const std::string& p) {
  std::error_code ec;
  return std::filesystem::exists(p, ec);
}

// The fingerprint of a run's inputs and of the whole plan (plan.json, the done markers): 64-bit
// FNV-1a, 16 hex digits, from the basis 1469598103934665603, which is FNV's offset basis
// 14695981039346656037 with its last digit dropped. The sweep has always hashed from it; it is
// kept so that sweep folders written before stay resumable.
constexpr std::uint64_t kSweepHashBasis = 1469598103934665603ULL;

std::string Fnv1a(const std::string& text) { return Fnv1a64Hex(text, kSweepHashBasis); }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string Joined(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

bool ParseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

// The overrides of one point, in the order they apply.
std::vector<std::string> PointOverrides(const SweepSpec& s, const SweepPoint& p) {
  std::vector<std::string> o;
  for (const SweepOverride& f : s.fixed)
    if (!f.where.empty()) o.push_back(f.text);
  for (const SweepValue& v : p.values) o.push_back(v.key + "=" + v.value);
  for (const SweepOverride& f : s.fixed)
    if (f.where.empty()) o.push_back(f.text);
  return o;
}

// Rewrites "--set KEY=VALUE: rest" into "SWEEP.yaml:LINE: grid.KEY[i]: rest (point ...)".
std::string Relocate(const SweepSpec& s, const SweepPoint& p, const std::string& msg) {
  std::string located;
  auto try_one = [&](const std::string& text, const std::string& where) {
    const std::string head = "--set " + text + ": ";
    if (located.empty() && !where.empty() && msg.compare(0, head.size(), head) == 0)
      located = where + ": " + msg.substr(head.size());
  };
  for (const SweepValue& v : p.values) try_one(v.key + "=" + v.value, v.where);
  for (const SweepOverride& f : s.fixed) try_one(f.text, f.where);
  if (located.empty()) located = msg;
  if (!p.values.empty()) {
    std::vector<std::string> kv;
    for (const SweepValue& v : p.values) kv.push_back(v.key + "=" + v.value);
    located += " (point " + std::to_string(p.index) + ": " + Joined(kv, ", ") + ")";
  }
  return located;
}

rl::LearnerSpec PointLearner(const SweepSpec& s, const formats::LoadedScenario& sc) {
  const bool paper = s.preset == "paper";
  return formats::ParseLearner(sc, paper ? rl::PaperLearner(false) : rl::TunedLearner(), !paper);
}

// Per policy; the first five as before 0.2.0, then the statistics of rl/statistics.h (paired:
// against control-aware when the sweep evaluates it, else the first policy; docs/sweeps.md).
std::vector<std::string> StatColumns() {
  return {"mean", "std_error", "median", "diverged", "ratio_to_control_aware", "mean_ci_lower", "mean_ci_upper",
          "quantile_99", "worst_1pct_share", "paired_ratio", "paired_ratio_ci_lower", "paired_ratio_ci_upper",
          "win_rate_vs_reference"};
}

const char* kCrashHook = "WCS_SWEEP_TEST_KILL_BEFORE_DONE";

}  // namespace

// ---------------------------------------------------------------------------------------------


SweepPlan PlanSweep(const SweepSpec& spec) {
  SweepPlan plan;
  plan.spec = spec;
  if (spec.kind == SweepKind::kTrain) plan.policy_columns.push_back("learned");
  for (const auto& p : spec.policies) plan.policy_columns.push_back(p);
  plan.columns = {"run", "point", "seed"};
  for (const auto& k : spec.keys) plan.columns.push_back(k);
  for (const auto& p : plan.policy_columns)
    for (const auto& c : StatColumns()) plan.columns.push_back(p + "." + c);
  plan.columns.push_back("train_seconds");
  plan.columns.push_back("seconds");

  std::string all = "columns: " + Joined(plan.columns, ",") + "\n";
  for (const SweepPoint& p : spec.points) {
    formats::LoadedScenario sc;
    rl::LearnerSpec learner;
    try {
      sc = formats::LoadScenario(spec.base, PointOverrides(spec, p));
      formats::BuildSystem(sc);
      learner = PointLearner(spec, sc);  // checked for baselines too: a bad learner: section is an error anywhere
    } catch (const InputError& e) {
      throw InputError(Relocate(spec, p, e.what()));
    } catch (const NumericalError& e) {
      throw NumericalError(Relocate(spec, p, e.what()));
    }
    for (int k = 0; k < spec.seed_count; ++k) {
      SweepRun r;
      r.point = p.index;
      r.index = p.index * spec.seed_count + k;
      r.seed = spec.seeds.empty() ? sc.spec.seed + static_cast<std::uint64_t>(k) : spec.seeds[static_cast<std::size_t>(k)];
      r.dir = "runs/" + p.name + "/seed-" + std::to_string(r.seed);
      rl::ScenarioSpec s = sc.spec;
      s.seed = r.seed;
      std::string inputs = std::string("run: ") + (spec.kind == SweepKind::kTrain ? "train" : "baselines") + "\n";
      inputs += "policies: " + Joined(spec.policies, ",") + "\n" + formats::ResolvedScenarioYaml(s);
      if (spec.kind == SweepKind::kTrain) {
        rl::LearnerSpec l = learner;
        l.train.seed = r.seed;
        inputs += "preset: " + spec.preset + "\n" + formats::LearnerYaml(l);
      }
      r.hash = Fnv1a(inputs);
      all += r.dir + " " + r.hash + "\n";
      plan.runs.push_back(r);
    }
  }
  plan.hash = Fnv1a(all);
  return plan;
}

bool InShard(const SweepRun& run, int shard, int shards) { return shards <= 1 || run.index % shards == shard; }

void PrepareSweepDirectory(const std::string& dir, const SweepPlan& plan, bool force) {
  // Shards started together prepare one at a time: the first writes the folder, the others find
  // its plan.
  formats::EnsureDirectory(std::filesystem::path(formats::BesidePath(dir, "")).parent_path().string());
  const formats::FileLock preparing(formats::BesidePath(dir, ".merge.lock"), formats::FileLock::Mode::kExclusive, /*wait=*/true);
  const std::string plan_path = dir + "/plan.json";
  const std::optional<std::string> old = formats::TryReadTextFile(plan_path, formats::kMaxSmallFileBytes);
  if (old) {
    std::string old_hash;
    try {
      old_hash = json::parse(*old).at("hash").get<std::string>();
    } catch (const std::exception&) {
      throw InputError(plan_path + ": not a sweep plan (cannot read its hash); use another --out");
    }
    if (old_hash == plan.hash) return;
    if (!force)
      throw InputError(plan_path + ": this folder holds a different sweep (plan hash " + old_hash + ", this sweep " +
                       plan.hash + "); use a new --out, or --force to rerun every run whose inputs changed");
  }
  // A new folder appears whole (sweep.yaml and plan.json) or not at all; in a folder that holds a
  // plan already (--force), the two files are replaced one after the other, each atomically.
  std::optional<formats::OutputDirectory> fresh;
  if (!old) fresh.emplace(dir, formats::OutputOptions{/*staged=*/true, /*lock=*/false, /*keep_files=*/true});
  const std::string target = fresh ? fresh->path() : dir;
  const SweepSpec& s = plan.spec;
  json j;
  j["wcs_version"] = WCS_VERSION;
  j["simd_target"] = simd::ActiveName();  // the kernels' instruction set (wcs/common/simd.h)
  j["sweep_file"] = s.path;
  j["name"] = s.name;
  j["base"] = s.base;
  j["run"] = s.kind == SweepKind::kTrain ? "train" : "baselines";
  j["hash"] = plan.hash;
  j["columns"] = plan.columns;
  j["policies"] = plan.policy_columns;
  j["keys"] = s.keys;
  j["axes"] = s.axes;
  j["seeds_per_point"] = s.seed_count;
  std::vector<std::string> fixed;
  for (const auto& f : s.fixed) fixed.push_back(f.text);
  j["overrides"] = fixed;
  json points = json::array();
  for (const SweepPoint& p : s.points) {
    json values = json::array();
    for (const SweepValue& v : p.values) values.push_back({{"key", v.key}, {"value", v.value}});
    points.push_back({{"index", p.index}, {"name", p.name}, {"values", values}});
  }
  j["points"] = points;
  json runs = json::array();
  for (const SweepRun& r : plan.runs)
    runs.push_back({{"index", r.index}, {"point", r.point}, {"seed", r.seed}, {"dir", r.dir}, {"hash", r.hash}});
  j["runs"] = runs;
  formats::WriteFileAtomic(target + "/sweep.yaml", formats::ReadTextFile(s.path, "the sweep file"));
  formats::WriteFileAtomic(target + "/plan.json", j.dump(1) + "\n");
  if (fresh) fresh->Commit();
}

bool RunIsDone(const std::string& dir, const std::string& run_dir, const std::string& hash) {
  const std::optional<std::string> marker = formats::TryReadTextFile(dir + "/" + run_dir + "/done", formats::kMaxSmallFileBytes);
  if (!marker || *marker != hash + "\n") return false;
  // The marker is written after row.csv; a damaged row.csv (truncated, edited, removed) makes the
  // run not done, for --status and --merge alike, and a rerun redoes it.
  std::optional<std::string> text;
  try {
    text = formats::TryReadTextFile(dir + "/" + run_dir + "/row.csv", formats::kMaxSmallFileBytes);
  } catch (const InputError&) {
    return false;
  }
  if (!text) return false;
  // The results beside it, also whole: a run folder is put in place in one step (ExecuteRun), so
  // a missing or empty one was removed or damaged after.
  for (const char* f : {"eval.csv", "evaluation.json"}) {
    std::error_code ec;
    const std::string path = dir + "/" + run_dir + "/" + f;
    if (!std::filesystem::is_regular_file(path, ec) || std::filesystem::file_size(path, ec) == 0 || ec) return false;
  }
  std::istringstream in(*text);
  std::string head, row, extra;
  if (!std::getline(in, head) || !std::getline(in, row) || std::getline(in, extra) || row.empty()) return false;
  return SplitCsvLine(head).size() == SplitCsvLine(row).size();
}

double ExecuteRun(const std::string& dir, const SweepPlan& plan, const SweepRun& run, int threads) {
  const auto start = std::chrono::steady_clock::now();
  const SweepSpec& s = plan.spec;
  const SweepPoint& p = s.points[static_cast<std::size_t>(run.point)];
  // The run is written into a staging folder beside its folder (runs/POINT/.seed-S.tmp-PID) and
  // put in place in one step at the end, done marker included: a run folder is whole or absent
  // (an older one, of other inputs after --force, stays until then). The sweep's lock makes
  // this process the only writer of the run.
  formats::EnsureDirectory(std::filesystem::path(dir + "/" + run.dir).parent_path().string());
  formats::OutputDirectory staged(dir + "/" + run.dir, formats::OutputOptions{/*staged=*/true, /*lock=*/false, /*keep_files=*/false});
  const std::string out = staged.path();

  formats::LoadedScenario sc = formats::LoadScenario(s.base, PointOverrides(s, p));
  sc.spec.seed = run.seed;
  rl::SimulationOptions so;
  so.episodes = sc.spec.test_episodes;
  so.horizon = sc.spec.test_horizon;
  so.seed = run.seed;
  so.threads = threads;

  rl::Evaluation ev;
  double train_seconds = 0.0;
  std::vector<std::unique_ptr<policy::AllocationPolicy>> baselines;
  if (s.kind == SweepKind::kTrain) {
    TrainJob job;
    job.scenario = sc;
    job.learner = PointLearner(s, sc);
    job.learner.train.seed = run.seed;
    job.learner.train.threads = threads;
    const TrainResult trained = RunTrainJob(job);
    train_seconds = trained.seconds;
    WriteTrainOutputs(out, job, trained);
    std::vector<const policy::AllocationPolicy*> all = {trained.policy.get()};
    for (const auto& name : s.policies) {
      baselines.push_back(rl::MakePolicy(name, *trained.system));
      all.push_back(baselines.back().get());
    }
    ev = rl::EvaluatePolicies(*trained.system, all, so);
  } else {
    const rl::System system = formats::BuildSystem(sc);
    std::vector<const policy::AllocationPolicy*> all;
    for (const auto& name : s.policies) {
      baselines.push_back(rl::MakePolicy(name, system));
      all.push_back(baselines.back().get());
    }
    ev = rl::EvaluatePolicies(system, all, so);
    formats::WriteFileAtomic(out + "/scenario.yaml", formats::ResolvedScenarioYaml(system.spec()));
  }
  formats::WriteFileAtomic(out + "/eval.csv", formats::EvaluationCsv(ev));
  formats::WriteFileAtomic(out + "/evaluation.json", formats::EvaluationJson(ev, "control-aware") + "\n");

  const rl::CostSummary* ca = nullptr;
  for (const auto& pe : ev.policies)
    if (pe.name == "control-aware") ca = &pe.summary;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<std::string> row = {std::to_string(run.index), std::to_string(run.point), std::to_string(run.seed)};
  for (const SweepValue& v : p.values) row.push_back(CsvField(v.value));
  for (const std::string& name : plan.policy_columns) {
    std::size_t k = ev.policies.size();
    for (std::size_t e = 0; e < ev.policies.size(); ++e)
      if (ev.policies[e].name == name) k = e;
    WCS_CHECK(k < ev.policies.size(), "policy " << name << " missing from the evaluation");
    const rl::CostSummary& c = ev.policies[k].summary;
    const rl::CostStatistics& st = ev.statistics.policies[k];
    const rl::PairedStatistics& ps = ev.statistics.paired[k];
    row.push_back(formats::FormatDouble(c.mean));
    row.push_back(formats::FormatDouble(c.std_error));
    row.push_back(formats::FormatDouble(c.median));
    row.push_back(std::to_string(c.diverged));
    row.push_back(ca ? formats::FormatDouble(c.mean / ca->mean) : "");
    for (double v : {st.mean_ci.lower, st.mean_ci.upper, st.quantile_99, st.worst_1pct_share, ps.ratio, ps.ratio_ci.lower,
                     ps.ratio_ci.upper, ps.win_rate})
      row.push_back(formats::FormatDouble(v));
  }
  row.push_back(s.kind == SweepKind::kTrain ? formats::FormatDouble(train_seconds) : "");
  row.push_back(formats::FormatDouble(seconds));
  std::vector<std::string> header;
  for (const auto& c : plan.columns) header.push_back(CsvField(c));
  formats::WriteFileAtomic(out + "/row.csv", Joined(header, ",") + "\n" + Joined(row, ",") + "\n");

  // Fault injection for the resume test (docs/sweeps.md): die between the results and the marker.
  if (const char* k = std::getenv(kCrashHook); k && std::to_string(run.index) == k) std::raise(SIGKILL);
  formats::WriteFileAtomic(out + "/done", run.hash + "\n");
  staged.Commit();
  return seconds;
}

namespace {

struct PlanFile {
  json j;
  std::vector<SweepRun> runs;
};

PlanFile ReadPlan(const std::string& dir) {
  const std::optional<std::string> text = formats::TryReadTextFile(dir + "/plan.json", formats::kMaxSmallFileBytes);
  if (!text) throw InputError(dir + ": no plan.json (not a sweep output folder, or the sweep has not started)");
  PlanFile pf;
  try {
    pf.j = json::parse(*text);
    for (const auto& r : pf.j.at("runs")) {
      SweepRun run;
      run.index = r.at("index").get<int>();
      run.point = r.at("point").get<int>();
      run.seed = r.at("seed").get<std::uint64_t>();
      run.dir = r.at("dir").get<std::string>();
      run.hash = r.at("hash").get<std::string>();
      pf.runs.push_back(run);
    }
  } catch (const std::exception& e) {
    throw InputError(dir + "/plan.json: cannot read the sweep plan: " + e.what());
  }
  return pf;
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// gnuplot: one panel per policy when there is a second axis (one line per value of it), else one
// panel with one line per policy. Columns of summary.csv: point, x, series, then per policy
// mean, err, ratio, ratio_err (from column 4).
std::string SweepFigureScript(const std::string& output, const std::string& title, const std::string& xlabel,
                              const std::string& series_label, const std::vector<std::string>& policies,
                              const std::vector<std::string>& series, bool ratio, bool logx,
                              const std::vector<int>& policy_index, const std::vector<double>& xs) {
  std::ostringstream os;
  const bool panels = !series.empty();
  const int n = static_cast<int>(policy_index.size());
  os << "set terminal pngcairo size " << (panels ? std::max(1000, 420 * n) : 1000) << ",600 noenhanced font 'Sans,11'\n"
     << "set datafile separator ','\nset grid\nset key below noenhanced\nset autoscale xfix\n"
     << "set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\nset output " << Quote(output) << "\n"
     << "set xlabel " << Quote(xlabel) << "\n"
     << "set ylabel " << Quote(ratio ? "mean test cost / control-aware" : "mean test cost") << "\n";
  // A log axis labelled at the swept values (at most 16), else at LogTicks: gnuplot's default
  // labels only the powers of ten, one tick over 1..12.
  if (logx) {
    if (!xs.empty() && xs.size() <= 16) {
      os << "set logscale x\nset format x '%g'\nset xtics (";
      for (std::size_t i = 0; i < xs.size(); ++i) os << (i ? ", " : "") << formats::FormatDouble(xs[i]);
      os << ")\n";
    } else if (!xs.empty() && xs.front() > 0) {
      os << LogAxisCommands("x", xs.front(), xs.back());
    } else {
      os << "set logscale x\nset format x '%g'\n";
    }
  }
  // Policies keep their colours of every other figure (PolicyColours); the series of the second
  // axis take the series styles (SeriesStyle), the same in every panel.
  const std::vector<std::string> colours = PolicyColours(policies);
  if (panels) {
    // Equal panels with shared margins (aligned axes); one key for all, centred below them.
    os << "set multiplot title " << Quote(title) << "\n";
  } else {
    os << "set title " << Quote(title) << "\n";
  }
  for (int k = 0; k < n; ++k) {
    const int pi = policy_index[static_cast<std::size_t>(k)];
    const int col = 4 + 4 * pi + (ratio ? 2 : 0);
    if (panels) {
      os << PanelMargins(0, k, 1, n, 0.08, 0.98, 0.26, 0.88, 0.1, 0.0);
      os << (k == 0 ? "set key at screen 0.5,0.07 center center horizontal\n" : "unset key\n");
      os << "set title " << Quote(policies[static_cast<std::size_t>(pi)]) << " textcolor rgb '"
         << colours[static_cast<std::size_t>(pi)] << "'\nplot ";
      for (std::size_t s = 0; s < series.size(); ++s)
        os << (s ? ", \\\n     " : "") << "'figure-data.csv' index " << s << " using 2:" << col << ":" << col + 1
           << " with yerrorlines lw 2 " << SeriesStyle(s) << " title " << Quote(series_label + " = " + series[s]);
      os << "\n";
    } else {
      os << (k ? ", \\\n     " : "plot ") << "'figure-data.csv' index 0 using 2:" << col << ":" << col + 1
         << " with yerrorlines lw 2 lc rgb '" << colours[static_cast<std::size_t>(pi)] << "' title "
         << Quote(policies[static_cast<std::size_t>(pi)]);
    }
  }
  if (!panels) os << "\n";
  if (panels) os << "unset multiplot\n";
  return os.str();
}

}  // namespace

int MergeSweep(const std::string& dir, bool figures, const std::string& command_line) {
  const PlanFile pf = ReadPlan(dir);
  // One merge at a time (shards finishing together, a --merge): each waits for the other.
  const formats::FileLock merging(formats::BesidePath(dir, ".merge.lock"), formats::FileLock::Mode::kExclusive, /*wait=*/true);
  const std::vector<std::string> columns = pf.j.at("columns").get<std::vector<std::string>>();
  std::vector<std::string> header;
  for (const auto& c : columns) header.push_back(CsvField(c));
  const std::string head = Joined(header, ",");
  std::string csv = head + "\n";
  int done = 0;
  // Per point: the rows of its done runs.
  std::map<int, std::vector<std::vector<std::string>>> by_point;
  for (const SweepRun& r : pf.runs) {
    if (!RunIsDone(dir, r.dir, r.hash)) continue;
    std::istringstream in(formats::TryReadTextFile(dir + "/" + r.dir + "/row.csv", formats::kMaxSmallFileBytes).value_or(""));
    std::string h, row;
    std::getline(in, h);
    std::getline(in, row);
    if (h != head || row.empty()) continue;  // written by another version of the plan
    csv += row + "\n";
    by_point[r.point].push_back(SplitCsvLine(row));
    ++done;
  }
  formats::WriteFileAtomic(dir + "/sweep.csv", csv);

  // summary.csv: per point, the mean over its seeds of each policy's mean cost and ratio, with
  // error bars: the standard error across seeds with two or more, else the run's own.
  const auto policies = pf.j.at("policies").get<std::vector<std::string>>();
  const auto axes = pf.j.at("axes").get<std::vector<std::vector<std::string>>>();
  const auto keys = pf.j.at("keys").get<std::vector<std::string>>();
  const std::size_t nstat = StatColumns().size();
  const std::size_t first_stat = 3 + keys.size();
  auto column_of = [&](const std::string& key) {
    return static_cast<std::size_t>(std::find(keys.begin(), keys.end(), key) - keys.begin()) + 3;
  };
  std::ostringstream summary;
  summary << "point,x,series";
  for (const auto& p : policies) summary << "," << p << ".mean," << p << ".err," << p << ".ratio," << p << ".ratio_err";
  summary << "\n";
  bool numeric = !axes.empty() && axes.size() <= 2;
  std::vector<std::string> series;
  bool logx = true;
  struct Line {
    double x;
    std::string series, text;
  };
  std::vector<Line> lines;  // for figure-data.csv: one block per series, sorted by x
  for (const auto& [point, rows] : by_point) {
    const std::string x = axes.empty() ? std::to_string(point) : rows[0][column_of(axes[0][0])];
    const std::string y = axes.size() >= 2 ? rows[0][column_of(axes[1][0])] : "";
    double xv = 0;
    if (!ParseNumber(x, &xv)) numeric = false;
    if (!(xv > 0)) logx = false;
    if (axes.size() >= 2 && std::find(series.begin(), series.end(), y) == series.end()) series.push_back(y);
    std::ostringstream line;
    line << point << "," << CsvField(x) << "," << CsvField(y);
    for (std::size_t pi = 0; pi < policies.size(); ++pi) {
      for (int which = 0; which < 2; ++which) {  // 0: cost, 1: ratio
        const std::size_t col = first_stat + pi * nstat + (which == 0 ? 0 : 4);
        std::vector<double> v;
        for (const auto& r : rows) {
          double d;
          if (col < r.size() && ParseNumber(r[col], &d)) v.push_back(d);
        }
        double mean = 0, err = 0;
        for (double d : v) mean += d;
        if (!v.empty()) mean /= static_cast<double>(v.size());
        if (v.size() >= 2) {
          double ss = 0;
          for (double d : v) ss += (d - mean) * (d - mean);
          err = std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
        } else if (which == 0 && v.size() == 1) {
          ParseNumber(rows[0][col + 1], &err);
        }
        line << "," << (v.empty() ? "" : formats::FormatDouble(mean)) << "," << (v.empty() ? "" : formats::FormatDouble(err));
      }
    }
    summary << line.str() << "\n";
    lines.push_back({xv, y, line.str()});
  }
  formats::WriteFileAtomic(dir + "/summary.csv", summary.str());
  std::vector<std::string> drawn;
  if (figures && numeric && !by_point.empty() && GnuplotAvailable()) {
    const std::string name = pf.j.at("name").get<std::string>();
    // A zip axis is labelled by its first key.
    auto label = [](const std::vector<std::string>& axis) { return axis[0] + (axis.size() > 1 ? " (and zipped keys)" : ""); };
    const std::string xlabel = label(axes[0]);
    const std::string slabel = axes.size() >= 2 ? axes[1][0] : "";
    std::vector<int> all, not_ca;
    for (std::size_t i = 0; i < policies.size(); ++i) {
      all.push_back(static_cast<int>(i));
      if (policies[i] != "control-aware") not_ca.push_back(static_cast<int>(i));
    }
    std::sort(series.begin(), series.end(), [](const std::string& a, const std::string& b) {
      double x, y;
      return ParseNumber(a, &x) && ParseNumber(b, &y) ? x < y : a < b;
    });
    std::stable_sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) { return a.x < b.x; });
    std::ostringstream data;  // gnuplot blocks (two blank lines apart), one per series
    const std::vector<std::string> blocks = series.empty() ? std::vector<std::string>{""} : series;
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      if (b) data << "\n\n";
      for (const Line& l : lines)
        if (l.series == blocks[b]) data << l.text << "\n";
    }
    formats::WriteFileAtomic(dir + "/figure-data.csv", data.str());
    std::vector<double> xs;
    for (const Line& l : lines)
      if (xs.empty() || xs.back() != l.x) xs.push_back(l.x);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
    RunGnuplot(dir, "sweep-cost",
               SweepFigureScript("sweep-cost.png", name + ": mean test cost (" + std::to_string(done) + " runs)", xlabel,
                                 slabel, policies, series, false, logx, all, xs));
    if (!not_ca.empty())
      RunGnuplot(dir, "sweep-ratio",
                 SweepFigureScript("sweep-ratio.png", name + ": cost relative to control-aware", xlabel, slabel, policies,
                                   series, true, logx, not_ca, xs));
    drawn = {"sweep-cost.png"};
    if (!not_ca.empty()) drawn.push_back("sweep-ratio.png");
  }

  // report.html: the status, summary.csv and sweep.csv as written, the figures of this merge, the
  // sweep file and the base scenario resolved with the sweep's fixed overrides.
  ReportPage page;
  page.title = "wcs sweep: " + pf.j.at("name").get<std::string>();
  page.command_line = command_line.empty() ? "wcs sweep --merge " + dir : command_line;
  std::string seeds;
  std::set<std::uint64_t> seen;
  for (const SweepRun& r : pf.runs)
    if (seen.insert(r.seed).second) seeds += (seeds.empty() ? "" : ",") + std::to_string(r.seed);
  double seconds = 0;
  const std::size_t seconds_col =
      static_cast<std::size_t>(std::find(columns.begin(), columns.end(), "seconds") - columns.begin());
  for (const auto& [point, rows] : by_point)
    for (const auto& r : rows) {
      double d;
      if (seconds_col < r.size() && ParseNumber(r[seconds_col], &d)) seconds += d;
    }
  char when[64];
  std::snprintf(when, sizeof when, "%.2f s (sum over the %d done runs)", seconds, done);
  const std::vector<std::string> fixed = pf.j.at("overrides").get<std::vector<std::string>>();
  std::string fixed_text;
  for (const auto& f : fixed) fixed_text += (fixed_text.empty() ? "" : ", ") + f;
  page.details = {{"base scenario", pf.j.at("base").get<std::string>() + (fixed.empty() ? "" : " with " + fixed_text)},
                  {"run", pf.j.at("run").get<std::string>()},
                  {"plan", pf.j.at("hash").get<std::string>()},
                  {"seeds", seeds},
                  {"runs done", std::to_string(done) + " of " + std::to_string(pf.runs.size())},
                  {"time", when}};
  page.tables = {{"status", "Status", SweepStatus(dir, 1)},
                 {"summary", "Summary per point (summary.csv)", summary.str()},
                 {"runs", "Runs (sweep.csv)", csv}};
  page.figures = drawn;
  page.inputs.push_back({"sweep-file", "Sweep file", formats::TryReadTextFile(dir + "/sweep.yaml", formats::kMaxSmallFileBytes).value_or("")});
  try {
    page.inputs.push_back({"scenario", "Resolved base scenario",
                           formats::ResolvedScenarioYaml(formats::LoadScenario(pf.j.at("base").get<std::string>(), fixed).spec)});
  } catch (const std::exception&) {
    // The base scenario is not readable from here (a --merge elsewhere): the sweep file names it.
  }
  WriteReportPage(dir, page);
  return done;
}

std::string SweepStatus(const std::string& dir, int shards) {
  const PlanFile pf = ReadPlan(dir);
  const int n = static_cast<int>(pf.runs.size());
  const int per_point = pf.j.at("seeds_per_point").get<int>();
  std::vector<int> state(pf.runs.size(), 0);  // 0 pending, 1 done, 2 failed
  std::map<int, int> point_done;
  int done = 0, failed = 0;
  for (std::size_t i = 0; i < pf.runs.size(); ++i) {
    const SweepRun& r = pf.runs[i];
    if (RunIsDone(dir, r.dir, r.hash)) {
      state[i] = 1;
      ++done;
      ++point_done[r.point];
    } else if (Exists(dir + "/" + r.dir + "/error.txt")) {
      state[i] = 2;
      ++failed;
    }
  }
  int points_complete = 0;
  for (const auto& [p, c] : point_done)
    if (c == per_point) ++points_complete;
  const int points = static_cast<int>(pf.j.at("points").size());
  std::ostringstream os;
  os << "sweep " << pf.j.at("name").get<std::string>() << " in " << dir << ": " << n << " runs (" << points << " points x "
     << per_point << " seeds), plan " << pf.j.at("hash").get<std::string>() << "\n"
     << "  done " << done << ", failed " << failed << ", pending " << n - done - failed << "; points complete "
     << points_complete << "/" << points << "\n";
  if (shards > 1)
    for (int s = 0; s < shards; ++s) {
      int t = 0, d = 0, f = 0;
      for (std::size_t i = 0; i < pf.runs.size(); ++i)
        if (InShard(pf.runs[i], s, shards)) ++t, d += state[i] == 1, f += state[i] == 2;
      os << "  shard " << s << "/" << shards << ": done " << d << "/" << t << ", failed " << f << ", pending " << t - d - f
         << "\n";
    }
  int listed = 0;
  for (std::size_t i = 0; i < pf.runs.size() && listed < 10; ++i)
    if (state[i] != 1) {
      os << "  " << (state[i] == 2 ? "failed  " : "pending ") << pf.runs[i].dir;
      if (state[i] == 2) {
        std::string e = formats::TryReadTextFile(dir + "/" + pf.runs[i].dir + "/error.txt", formats::kMaxSmallFileBytes).value_or("");
        if (!e.empty() && e.back() == '\n') e.pop_back();
        os << ": " << e;
      }
      os << "\n";
      ++listed;
    }
  if (n - done > listed) os << "  ... and " << n - done - listed << " more not done\n";
  return os.str();
}

}  // namespace wcs::studies

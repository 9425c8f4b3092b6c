#include "wcs/formats/checkpoint.h"

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/version.h"

namespace wcs::formats {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "wcs-checkpoint";
constexpr int kFormatVersion = 1;

// Doubles as JSON numbers (nlohmann writes the shortest form that reads back exactly); the
// non-finite ones, which JSON lacks, as the strings "inf", "-inf", "nan".
json Num(double v) { return std::isfinite(v) ? json(v) : json(FormatDouble(v)); }

double ToDouble(const json& j) {
  if (j.is_number()) return j.get<double>();
  const std::string s = j.get<std::string>();
  if (s == "inf") return HUGE_VAL;
  if (s == "-inf") return -HUGE_VAL;
  if (s == "nan") return std::nan("");
  throw InputError("expected a number, got \"" + s + "\"");
}

json VectorJson(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(Num(v[i]));
  return a;
}

Eigen::VectorXd JsonVector(const json& a) {
  if (!a.is_array()) throw InputError("expected a list of numbers");
  Eigen::VectorXd v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = ToDouble(a[i]);
  return v;
}

}  // namespace

std::string CheckpointPath(const std::string& dir) { return dir + "/checkpoint.json"; }

void WriteCheckpoint(const std::string& dir, const TrainCheckpoint& c) {
  json j;
  j["format"] = kFormat;
  j["format_version"] = kFormatVersion;
  j["wcs_version"] = WCS_VERSION;
  j["scenario"] = c.scenario_name;
  j["scenario_hash"] = c.scenario_hash;
  j["seed"] = c.seed;
  j["next_iteration"] = c.next_iteration;
  j["configuration"] = c.configuration;
  j["pretrain"] = {{"iterations", c.pretrain.iterations},
                   {"initial_loss", Num(c.pretrain.initial_loss)},
                   {"final_loss", Num(c.pretrain.final_loss)}};
  j["policy"] = {{"params", VectorJson(c.params)},
                 {"normalisation_offset", VectorJson(c.norm_offset)},
                 {"normalisation_scale", VectorJson(c.norm_scale)}};
  j["adam"] = {{"steps", c.adam_steps}, {"m", VectorJson(c.adam_m)}, {"v", VectorJson(c.adam_v)}};
  if (c.critic) {
    const TrainCheckpoint::CriticState& k = *c.critic;
    j["critic"] = {{"fitted", k.fitted},
                   {"params", VectorJson(k.params)},
                   {"normalisation_offset", VectorJson(k.norm_offset)},
                   {"normalisation_scale", VectorJson(k.norm_scale)},
                   {"target_offset", Num(k.target_offset)},
                   {"target_scale", Num(k.target_scale)},
                   {"adam", {{"steps", k.adam_steps}, {"m", VectorJson(k.adam_m)}, {"v", VectorJson(k.adam_v)}}}};
  }
  json rows = json::array();
  for (const rl::IterationStats& s : c.history) {
    json row = {s.iteration, Num(s.mean_cost), Num(s.std_cost), Num(s.grad_norm), Num(s.exploration_std),
                Num(s.learning_rate), s.diverged, s.skipped, Num(s.seconds)};
    if (c.constrained) {
      row.push_back(Num(s.mean_power));
      row.push_back(Num(s.dual));
    }
    rows.push_back(row);
  }
  j["history_columns"] = {"iteration", "mean_cost", "std_cost", "grad_norm", "exploration_std", "learning_rate",
                          "diverged", "skipped", "seconds"};
  if (c.constrained) {
    j["history_columns"].push_back("mean_power");
    j["history_columns"].push_back("dual");
  }
  j["history"] = rows;
  WriteFileAtomic(CheckpointPath(dir), j.dump() + "\n");
}

TrainCheckpoint ReadCheckpoint(const std::string& dir) {
  const std::string path = CheckpointPath(dir);
  const std::optional<std::string> text = TryReadTextFile(path, kMaxJsonFileBytes);
  WCS_REQUIRE(text, "--resume: " << path << ": no checkpoint to resume from (the run finished, or was not started with this --out)");
  json j;
  try {
    j = json::parse(*text);
  } catch (const json::exception& e) {
    throw InputError(path + ": not a valid checkpoint (truncated or not JSON): " + e.what());
  }
  std::string key;
  auto get = [&](const char* k) -> const json& {
    key = k;
    WCS_REQUIRE(j.is_object() && j.contains(k), path << ": " << k << ": missing (is this a wcs checkpoint?)");
    return j.at(k);
  };
  // A counter: an integer written as one, in [lo, hi] (nlohmann's get<int> would truncate 2.5
  // and wrap 1e12).
  auto counter = [&](const json& v, const std::string& what, long long lo, long long hi) -> long long {
    WCS_REQUIRE(v.is_number_integer() && v.get<long long>() >= lo && v.get<long long>() <= hi,
                path << ": " << what << ": expected an integer in [" << lo << ", " << hi << "], got "
                     << (v.dump().size() > 40 ? v.dump().substr(0, 40) + "..." : v.dump()));
    return v.get<long long>();
  };
  constexpr long long kIntMax = std::numeric_limits<int>::max();
  TrainCheckpoint c;
  try {
    WCS_REQUIRE(get("format") == kFormat, path << ": format: expected \"" << kFormat << "\", got " << get("format").dump());
    WCS_REQUIRE(get("format_version") == kFormatVersion,
                path << ": format_version: expected " << kFormatVersion << ", got " << get("format_version").dump());
    c.scenario_name = get("scenario").get<std::string>();
    c.scenario_hash = get("scenario_hash").get<std::string>();
    c.seed = get("seed").get<std::uint64_t>();
    c.next_iteration = static_cast<int>(counter(get("next_iteration"), "next_iteration", 0, kIntMax));
    c.configuration = get("configuration").get<std::string>();
    const json& pre = get("pretrain");
    key = "pretrain";
    c.pretrain.iterations = static_cast<int>(counter(pre.at("iterations"), "pretrain.iterations", 0, kIntMax));
    c.pretrain.initial_loss = ToDouble(pre.at("initial_loss"));
    c.pretrain.final_loss = ToDouble(pre.at("final_loss"));
    const json& pol = get("policy");
    key = "policy";
    c.params = JsonVector(pol.at("params"));
    c.norm_offset = JsonVector(pol.at("normalisation_offset"));
    c.norm_scale = JsonVector(pol.at("normalisation_scale"));
    const json& adam = get("adam");
    key = "adam";
    c.adam_steps = static_cast<long>(counter(adam.at("steps"), "adam.steps", 0, std::numeric_limits<long>::max()));
    c.adam_m = JsonVector(adam.at("m"));
    c.adam_v = JsonVector(adam.at("v"));
    if (j.contains("critic")) {
      const json& cr = get("critic");
      key = "critic";
      TrainCheckpoint::CriticState k;
      WCS_REQUIRE(cr.is_object() && cr.contains("fitted") && cr.at("fitted").is_boolean(),
                  path << ": critic.fitted: expected true or false");
      k.fitted = cr.at("fitted").get<bool>();
      k.params = JsonVector(cr.at("params"));
      k.norm_offset = JsonVector(cr.at("normalisation_offset"));
      k.norm_scale = JsonVector(cr.at("normalisation_scale"));
      k.target_offset = ToDouble(cr.at("target_offset"));
      k.target_scale = ToDouble(cr.at("target_scale"));
      const json& ca = cr.at("adam");
      k.adam_steps = static_cast<long>(counter(ca.at("steps"), "critic.adam.steps", 0, std::numeric_limits<long>::max()));
      k.adam_m = JsonVector(ca.at("m"));
      k.adam_v = JsonVector(ca.at("v"));
      WCS_REQUIRE(k.params.allFinite() && k.adam_m.allFinite() && k.adam_v.allFinite() && (k.adam_v.array() >= 0).all(),
                  path << ": critic: expected finite parameters and moments (second moments >= 0)");
      WCS_REQUIRE(k.adam_m.size() == k.params.size() && k.adam_v.size() == k.params.size(),
                  path << ": critic.adam: expected " << k.params.size() << " moments, got " << k.adam_m.size() << " and "
                       << k.adam_v.size());
      c.critic = std::move(k);
    }
    if (j.contains("history_columns") && j.at("history_columns").is_array())
      c.constrained = j.at("history_columns").size() == 11;
    const std::size_t columns = c.constrained ? 11 : 9;
    const json& rows = get("history");
    key = "history";
    WCS_REQUIRE(rows.is_array() && static_cast<int>(rows.size()) == c.next_iteration,
                path << ": history: expected " << c.next_iteration << " rows (next_iteration), got "
                     << (rows.is_array() ? rows.size() : 0));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const json& r = rows[i];
      WCS_REQUIRE(r.is_array() && r.size() == columns, path << ": history[" << i << "]: expected " << columns << " columns");
      rl::IterationStats s;
      const std::string row = "history[" + std::to_string(i) + "]";
      s.iteration = static_cast<int>(counter(r[0], row + ".iteration", 0, kIntMax));
      s.mean_cost = ToDouble(r[1]);
      s.std_cost = ToDouble(r[2]);
      s.grad_norm = ToDouble(r[3]);
      s.exploration_std = ToDouble(r[4]);
      s.learning_rate = ToDouble(r[5]);
      s.diverged = static_cast<int>(counter(r[6], row + ".diverged", 0, kIntMax));
      s.skipped = static_cast<int>(counter(r[7], row + ".skipped", 0, 1));
      s.seconds = ToDouble(r[8]);
      if (c.constrained) {
        s.mean_power = ToDouble(r[9]);
        s.dual = ToDouble(r[10]);
      }
      WCS_REQUIRE(s.iteration == static_cast<int>(i), path << ": history[" << i << "]: iteration " << s.iteration << " out of order");
      c.history.push_back(s);
    }
  } catch (const json::exception& e) {
    throw InputError(path + ": " + key + ": malformed checkpoint: " + e.what());
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.rfind(path, 0) == 0) throw;
    throw InputError(path + ": " + key + ": " + what);
  }
  WCS_REQUIRE(c.params.allFinite() && c.adam_m.allFinite() && c.adam_v.allFinite(),
              path << ": policy/adam: contains non-finite numbers");
  WCS_REQUIRE(c.adam_m.size() == c.params.size() && c.adam_v.size() == c.params.size(),
              path << ": adam: expected " << c.params.size() << " moments, got " << c.adam_m.size() << " and " << c.adam_v.size());
  WCS_REQUIRE(c.norm_offset.size() == c.norm_scale.size(),
              path << ": policy: expected as many normalisation offsets as scales, got " << c.norm_offset.size() << " and "
                   << c.norm_scale.size());
  WCS_REQUIRE(c.norm_offset.allFinite() && c.norm_scale.allFinite() && (c.norm_scale.array() > 0).all(),
              path << ": policy: expected finite normalisation offsets and finite scales > 0");
  WCS_REQUIRE((c.adam_v.array() >= 0).all(), path << ": adam.v: expected second moments >= 0");
  return c;
}

std::string FirstDifference(const std::string& a, const std::string& b) {
  if (a == b) return "";
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  std::string section;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(sa, la)), gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga) la = "(end)";
    if (!gb) lb = "(end)";
    if (la != lb || (!ga && !gb)) {
      auto trim = [](std::string s) {
        const auto p = s.find_first_not_of(' ');
        s = p == std::string::npos ? "" : s.substr(p);
        return s.size() > 80 ? s.substr(0, 80) + "..." : s;
      };
      return "'" + trim(la) + "' (checkpoint) vs '" + trim(lb) + "' (now)" + (section.empty() ? "" : " in " + section);
    }
    if (!la.empty() && la[0] != ' ' && la.back() == ':') section = la.substr(0, la.size() - 1);
  }
}

}  // namespace wcs::formats

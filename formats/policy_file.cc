#include "wcs/formats/policy_file.h"

#include <cmath>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "wcs/common/check.h"
#include "wcs/common/hash.h"
#include "wcs/formats/output.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/version.h"

namespace wcs::formats {

using nlohmann::json;

namespace {
constexpr const char* kFormat = "wcs-policy";
constexpr int kFormatVersion = 1;

// A JSON value for a message: compact, cut after 60 characters.
std::string OneLineJson(const json& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 60) + "..." : s;
}

json VectorJson(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}
}  // namespace

std::string ScenarioHash(const rl::ScenarioSpec& spec) {
  rl::ScenarioSpec s = spec;
  const rl::ScenarioSpec defaults;
  s.seed = 0;
  s.name = "";
  s.train_episodes = defaults.train_episodes;
  s.train_horizon = defaults.train_horizon;
  s.test_episodes = defaults.test_episodes;
  s.test_horizon = defaults.test_horizon;
  return Fnv1a64Hex(ResolvedScenarioYaml(s));
}

std::string PolicyJson(const policy::LearnedPolicy& p, const PolicyFileInfo& info) {
  const auto& c = p.config();
  json j;
  j["format"] = kFormat;
  j["format_version"] = kFormatVersion;
  j["wcs_version"] = WCS_VERSION;
  j["scenario"] = info.scenario_name;
  j["scenario_hash"] = info.scenario_hash;
  j["seed"] = info.seed;
  j["iterations"] = info.iterations;
  if (info.average_power > 0) j["average_power"] = info.average_power;
  j["architecture"] = policy::ToString(c.architecture);
  j["features"] = policy::ToString(c.features);
  j["hidden"] = c.hidden;
  j["embedding_dim"] = c.embedding_dim;
  j["unused_power_logit"] = c.unused_power_logit;
  if (c.interference_graph) j["graph"] = "interference";  // absent: none, as in earlier files
  if (c.plant_growth) j["plant_growth"] = true;  // absent: false, as in earlier files
  if (c.time_input) j["time_horizon"] = c.time_horizon;  // absent: no time input, as in earlier files
  if (c.log_fading) j["log_fading"] = true;              // absent: false, as in earlier files
  if (c.log_state) j["log_state"] = true;                // absent: false, as in earlier files
  j["precision"] = policy::ToString(c.precision);
  j["head"] = policy::ToString(c.head);
  if (info.exploration_std > 0 && c.head != policy::PolicyHead::kDirichlet) j["exploration_std"] = info.exploration_std;
  j["plants"] = p.m();
  if (p.trained_plants() != p.m()) j["trained_plants"] = p.trained_plants();  // absent: plants
  j["state_dim"] = p.state_dim();
  if (p.fading_memory() > 0) j["fading_memory"] = p.fading_memory();  // absent: 0, as in earlier files
  j["p_max"] = p.p_max();
  j["layer_sizes"] = p.network().layer_sizes();
  j["normalisation"] = {{"offset", VectorJson(p.normalisation_offset())}, {"scale", VectorJson(p.normalisation_scale())}};
  j["params"] = VectorJson(p.params());
  return j.dump(1) + "\n";
}

std::unique_ptr<policy::LearnedPolicy> LoadPolicy(const std::string& path, const rl::System& system,
                                                  bool allow_other_scenario, PolicyFileInfo* info) {
  const std::string text = ReadTextFile(path, "the policy file", kMaxJsonFileBytes);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    throw InputError(path + ": not a valid policy file (truncated or not JSON): " + e.what());
  }
  std::string current;  // the key being read, for messages about its value
  auto get = [&](const char* key) -> const json& {
    current = key;
    WCS_REQUIRE(j.is_object() && j.contains(key), path << ": " << key << ": missing (is this a wcs policy file?)");
    return j.at(key);
  };
  // An integer written as one (9, not 9.5 or 9.0 or "9"), in [lo, hi].
  auto integer = [&](const char* key, long long lo, long long hi) -> long long {
    const json& v = get(key);
    WCS_REQUIRE(v.is_number_integer() && v.get<long long>() >= lo && v.get<long long>() <= hi,
                path << ": " << key << ": expected an integer in [" << lo << ", " << hi << "], got " << OneLineJson(v));
    return v.get<long long>();
  };
  try {
    WCS_REQUIRE(get("format") == kFormat, path << ": format: expected \"" << kFormat << "\", got " << get("format").dump());
    WCS_REQUIRE(get("format_version") == kFormatVersion,
                path << ": format_version: expected " << kFormatVersion << ", got " << get("format_version").dump());
    const std::string hash = get("scenario_hash").get<std::string>();
    const std::string want = ScenarioHash(system.spec());
    WCS_REQUIRE(allow_other_scenario || hash == want,
                path << ": scenario_hash: the policy was trained on scenario '" << get("scenario").get<std::string>()
                     << "' (" << hash << "), not on this one (" << want
                     << "); pass --allow-other-scenario to evaluate it anyway");
    policy::LearnedPolicyConfig c;
    const std::string arch = get("architecture").get<std::string>();
    WCS_REQUIRE(policy::ParseArchitecture(arch, &c.architecture),
                path << ": architecture: expected central, per-plant or deep-set, got '" << arch << "'");
    const std::string feat = get("features").get<std::string>();
    WCS_REQUIRE(feat == "raw" || feat == "scale-invariant", path << ": features: expected raw or scale-invariant, got '" << feat << "'");
    c.features = feat == "raw" ? policy::InputFeatures::kRaw : policy::InputFeatures::kScaleInvariant;
    {
      const json& h = get("hidden");
      WCS_REQUIRE(h.is_array() && !h.empty() && h.size() <= static_cast<std::size_t>(policy::kMaxHiddenLayers),
                  path << ": hidden: expected a list of 1 to " << policy::kMaxHiddenLayers << " layer sizes, got " << OneLineJson(h));
      for (const json& w : h)
        WCS_REQUIRE(w.is_number_integer() && w.get<long long>() >= 1 && w.get<long long>() <= policy::kMaxLayerWidth,
                    path << ": hidden: expected layer sizes (integers in [1, " << policy::kMaxLayerWidth << "]), got "
                         << OneLineJson(w));
      c.hidden = h.get<std::vector<int>>();
    }
    c.embedding_dim = static_cast<int>(integer("embedding_dim", 0, 64));
    c.unused_power_logit = get("unused_power_logit").get<bool>();
    if (j.contains("graph")) {
      const json& g = get("graph");
      WCS_REQUIRE(g == "none" || g == "interference", path << ": graph: expected none or interference, got " << OneLineJson(g));
      c.interference_graph = g == "interference";
    }
    if (j.contains("plant_growth")) {
      const json& g = get("plant_growth");
      WCS_REQUIRE(g.is_boolean(), path << ": plant_growth: expected true or false, got " << OneLineJson(g));
      c.plant_growth = g.get<bool>();
    }
    if (j.contains("log_fading")) {
      const json& g = get("log_fading");
      WCS_REQUIRE(g.is_boolean(), path << ": log_fading: expected true or false, got " << OneLineJson(g));
      c.log_fading = g.get<bool>();
    }
    if (j.contains("log_state")) {
      const json& g = get("log_state");
      WCS_REQUIRE(g.is_boolean(), path << ": log_state: expected true or false, got " << OneLineJson(g));
      c.log_state = g.get<bool>();
    }
    if (j.contains("time_horizon")) {
      c.time_input = true;
      c.time_horizon = static_cast<int>(integer("time_horizon", 1, 1000000));
    }
    if (j.contains("precision")) {  // absent in files written before the option existed: float64
      const std::string prec = get("precision").get<std::string>();
      WCS_REQUIRE(prec == "float64" || prec == "float32", path << ": precision: expected float64 or float32, got '" << prec << "'");
      c.precision = prec == "float32" ? policy::MlpPrecision::kFloat32 : policy::MlpPrecision::kFloat64;
    }
    if (j.contains("head")) {  // absent in files written before the option existed: gaussian-softmax
      const json& h = get("head");
      WCS_REQUIRE(h.is_string() && policy::ParsePolicyHead(h.get<std::string>(), &c.head),
                  path << ": head: expected gaussian-softmax, dirichlet or water-fill, got " << OneLineJson(h));
    }
    const long long plants = integer("plants", 1, 1000000000);
    const long long state_dim = integer("state_dim", 1, 1000000000);
    if (c.architecture == policy::Architecture::kDeepSet) {
      // Parameters independent of m: any number of plants of the trained per-plant state dimension.
      const long long d = state_dim / plants;
      const policy::SystemLayout& layout = system.layout();
      bool fits = state_dim % plants == 0;
      for (const auto& p : layout.plants) fits = fits && p.dim == d;
      WCS_REQUIRE(fits, path << ": state_dim: the deep-set policy expects plants of state dimension " << d
                             << " (" << state_dim << " entries over " << plants << " plants), the scenario's plants differ");
    } else {
      WCS_REQUIRE(plants == system.m(), path << ": plants: the policy is for " << plants << " plants, the scenario has "
                                             << system.m() << " (only a deep-set policy runs on another number of plants)");
      WCS_REQUIRE(state_dim == system.state_dim(),
                  path << ": state_dim: the policy expects " << state_dim << " state entries, the scenario has "
                       << system.state_dim());
    }
    {
      // The earlier fading observations are inputs of the network: the scenario must keep as many.
      const long long memory = j.contains("fading_memory") ? integer("fading_memory", 0, rl::kMaxFadingMemory) : 0;
      WCS_REQUIRE(memory == system.layout().fading_memory,
                  path << ": fading_memory: the policy takes " << memory
                       << " earlier fading observations as inputs, the scenario's observation.fading_memory is "
                       << system.layout().fading_memory);
    }
    std::unique_ptr<policy::LearnedPolicy> pol;
    try {  // its sizes are checked (caps of docs/reliability.md) before anything is allocated
      pol = std::make_unique<policy::LearnedPolicy>(system.layout(), c);
    } catch (const InputError& e) {
      throw InputError(path + ": " + e.what());
    }
    // A deep-set policy bounds its state features by the size it was trained at (trained_plants()).
    pol->set_trained_plants(static_cast<int>(j.contains("trained_plants") ? integer("trained_plants", 1, 1000000000) : plants));
    WCS_REQUIRE(get("layer_sizes").get<std::vector<int>>() == pol->network().layer_sizes(),
                path << ": layer_sizes: do not match the architecture and the scenario");
    const auto params = get("params").get<std::vector<double>>();
    WCS_REQUIRE(static_cast<Eigen::Index>(params.size()) == pol->num_params(),
                path << ": params: expected " << pol->num_params() << " numbers, got " << params.size());
    pol->set_params(Eigen::Map<const Eigen::VectorXd>(params.data(), params.size()));
    const json& nrm = get("normalisation");
    WCS_REQUIRE(nrm.is_object() && nrm.contains("offset") && nrm.contains("scale"),
                path << ": normalisation: expected {offset, scale}");
    const auto off = nrm.at("offset").get<std::vector<double>>();
    const auto sc = nrm.at("scale").get<std::vector<double>>();
    try {
      pol->set_normalisation(Eigen::Map<const Eigen::VectorXd>(off.data(), off.size()),
                             Eigen::Map<const Eigen::VectorXd>(sc.data(), sc.size()));
    } catch (const InputError& e) {
      throw InputError(path + ": " + e.what());
    }
    WCS_REQUIRE(pol->params().allFinite(), path << ": params: contains non-finite numbers");
    if (info) {
      info->scenario_name = get("scenario").get<std::string>();
      info->scenario_hash = hash;
      info->seed = get("seed").get<std::uint64_t>();
      info->iterations = static_cast<int>(integer("iterations", 0, std::numeric_limits<int>::max()));
      if (j.contains("exploration_std")) {
        const json& a = get("exploration_std");
        WCS_REQUIRE(a.is_number() && a.get<double>() > 0 && std::isfinite(a.get<double>()),
                    path << ": exploration_std: expected a number > 0, got " << OneLineJson(a));
        info->exploration_std = a.get<double>();
      }
      if (j.contains("average_power")) {
        const json& a = get("average_power");
        WCS_REQUIRE(a.is_number() && a.get<double>() > 0, path << ": average_power: expected a number > 0, got " << OneLineJson(a));
        info->average_power = a.get<double>();
      }
    }
    return pol;
  } catch (const json::exception& e) {
    throw InputError(path + ": " + current + ": malformed policy file: " + e.what());
  }
}

}  // namespace wcs::formats

// Scenario files: the typed parse of a composed tree into an rl::ScenarioSpec (the format is in
// docs/scenario-format.md). Every error is one line "FILE:LINE: KEY.PATH: what was expected, what
// was found".

#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/scenario_internal.h"
#include "formats/yaml_reader.h"
#include "wcs/channel/channel_model.h"
#include "wcs/common/check.h"
#include "wcs/plants/expression_plant.h"
#include "wcs/plants/plant.h"

namespace wcs::formats {

namespace {

// ---------------------------------------------------------------------------------------------
// Keys

const std::vector<std::string> kTopKeys = {
    "name", "sample_period", "dynamics", "power_budget", "seed", "plant_defaults", "plants",
    "observation", "loss_action", "discount", "train", "test", "integrator",
    "channel",   // the channel model options (docs/channel-models.md)
    "learner"};  // learner: options of wcs train, read by formats/learner_section.cc
const std::vector<std::string> kPerPlantKeys = {"controller", "process_noise", "initial_state",
                                                "cost", "fading_rate", "input_limits"};
const std::vector<std::string> kModels = {"scalar", "linear", "pendulum", "cartpole", "expression"};

std::vector<std::string> ModelParameters(const std::string& model) {
  if (model == "scalar") return {"alpha", "beta"};
  if (model == "linear") return {"Ac", "Bc"};
  if (model == "pendulum") return {"g", "length", "mass", "damping"};
  if (model == "cartpole") return {"g", "cart_mass", "pole_mass", "half_length"};
  if (model == "expression") return {"states", "inputs", "params", "f", "jacobian", "operating_point"};
  return {};
}

// ---------------------------------------------------------------------------------------------
// Plants

class ScenarioParser {
 public:
  explicit ScenarioParser(const YamlReader& L) : L_(L) {}

  // `root` is the composed tree (ComposeScenario): YAML syntax and documents are checked there.
  LoadedScenario Parse(const YAML::Node& root) {
    try {
      return ParseRoot(root);
    } catch (const YAML::Exception& e) {  // should not happen: every access is checked
      L_.Fail(e.mark.line >= 0 ? e.mark.line + 1 : 0, "", "invalid YAML: " + e.msg);
    }
  }

 private:
  using MapView = YamlReader::MapView;

  LoadedScenario ParseRoot(const YAML::Node& root) {
    LoadedScenario out;
    out.path = L_.file();
    rl::ScenarioSpec& spec = out.spec;

    Src rs{root, "", L_.Line(root, 1)};
    if (!root.IsMap())
      L_.Fail(rs.line, "", "expected a map of scenario keys (sample_period, power_budget, plants, ...), got " +
                                Describe(root));
    const MapView top = L_.ReadMap(rs, &kTopKeys);

    if (auto s = L_.Get(top, "name")) {
      spec.name = L_.String(*s);
      if (spec.name.empty()) L_.Fail(*s, "expected a non-empty name, got an empty string");
    }
    spec.sample_period = L_.Number(Rec("sample_period", L_.Require(top, "sample_period", "the sample period Ts in s")));
    if (auto s = L_.Get(top, "dynamics")) {
      const std::string d = L_.OneOf(*s, {"linear", "nonlinear", "linearised"});
      spec.dynamics = d == "linear"      ? rl::Dynamics::kLinear
                      : d == "nonlinear" ? rl::Dynamics::kNonlinear
                                         : rl::Dynamics::kLinearised;
    }
    spec.p_max = L_.Number(Rec("power_budget", L_.Require(top, "power_budget", "p_max, the power budget per sample instant")));
    if (auto s = L_.Get(top, "seed")) spec.seed = L_.Seed(*s);

    if (auto s = L_.Get(top, "observation")) {
      static const std::vector<std::string> keys = {"state_variance", "fading_variance",
                                                    "controller_uses_observation", "estimator",
                                                    "fading_memory", "fading_delay"};
      const MapView m = L_.ReadMap(*s, &keys);
      if (auto v = L_.Get(m, "state_variance")) spec.observation_state_variance = L_.Number(Rec("observation.state_variance", *v));
      if (auto v = L_.Get(m, "fading_variance")) spec.observation_fading_variance = L_.Number(Rec("observation.fading_variance", *v));
      if (auto v = L_.Get(m, "controller_uses_observation")) spec.controller_uses_observation = L_.Bool(*v);
      if (auto v = L_.Get(m, "fading_memory"))
        spec.fading_memory = static_cast<int>(L_.Integer(Rec("observation.fading_memory", *v), 0, rl::kMaxFadingMemory));
      if (auto v = L_.Get(m, "fading_delay"))
        spec.fading_delay = static_cast<int>(L_.Integer(Rec("observation.fading_delay", *v), 0, rl::kMaxFadingDelay));
      if (auto v = L_.Get(m, "estimator"))
        spec.estimator = L_.OneOf(Rec("observation.estimator", *v), {"none", "kalman"}) == "kalman" ? rl::Estimator::kKalman
                                                                                                     : rl::Estimator::kNone;
    }
    // channel: the control side's key (the packet delay).
    if (auto s = L_.Get(top, "loss_action")) {
      spec.loss_action = L_.OneOf(*s, {"operating-point", "hold"}) == "hold" ? rl::LossAction::kHold
                                                                            : rl::LossAction::kOperatingPoint;
    }
    if (auto s = L_.Get(top, "discount")) spec.discount = L_.Number(Rec("discount", *s));
    static const std::vector<std::string> run_keys = {"episodes", "horizon"};
    // Integers of the int range (their lower bounds are ScenarioSpec::Validate's).
    constexpr long long kIntMin = std::numeric_limits<int>::min(), kIntMax = std::numeric_limits<int>::max();
    // Caps (docs/reliability.md), the same as those of the --episodes and --horizon flags.
    auto integer = [&](const char* key, const Src& v, long long cap) {
      const long long n = L_.Integer(Rec(key, v), kIntMin, kIntMax);
      if (n > cap) L_.Fail(v, "expected an integer <= " + std::to_string(cap) + " (the cap of " + key + "), got " + std::to_string(n));
      return static_cast<int>(n);
    };
    if (auto s = L_.Get(top, "train")) {
      const MapView m = L_.ReadMap(*s, &run_keys);
      if (auto v = L_.Get(m, "episodes")) spec.train_episodes = integer("train.episodes", *v, 10000000);
      if (auto v = L_.Get(m, "horizon")) spec.train_horizon = integer("train.horizon", *v, 1000000);
    }
    if (auto s = L_.Get(top, "test")) {
      const MapView m = L_.ReadMap(*s, &run_keys);
      if (auto v = L_.Get(m, "episodes")) spec.test_episodes = integer("test.episodes", *v, 100000000);
      if (auto v = L_.Get(m, "horizon")) spec.test_horizon = integer("test.horizon", *v, 10000000);
    }
    if (auto s = L_.Get(top, "integrator")) {
      static const std::vector<std::string> keys = {"method", "rtol", "atol", "max_steps"};
      const MapView m = L_.ReadMap(*s, &keys);
      auto& io = spec.integrator;
      if (auto v = L_.Get(m, "method"))
        io.method = L_.OneOf(*v, {"bdf", "adams"}) == "adams" ? plants::IntegratorOptions::Method::kAdams
                                                              : plants::IntegratorOptions::Method::kBdf;
      if (auto v = L_.Get(m, "rtol")) io.rtol = L_.Number(Rec("integrator.rtol", *v));
      if (auto v = L_.Get(m, "atol")) io.atol = L_.Number(Rec("integrator.atol", *v));
      if (auto v = L_.Get(m, "max_steps"))
        io.max_steps = static_cast<long>(L_.Integer(Rec("integrator.max_steps", *v), std::numeric_limits<long>::min(),
                                                    std::numeric_limits<long>::max()));
    }

    if (auto s = L_.Get(top, "plant_defaults")) {
      defaults_ = L_.ReadMap(*s, &kPerPlantKeys,
                             " (name, model and model parameters belong in each plant entry)");
      has_defaults_ = true;
    }

    const Src plants = L_.Require(top, "plants", "the list of plants");
    if (!plants.node.IsSequence()) L_.Fail(plants, "expected a list of plants, got " + Describe(plants.node));
    if (plants.node.size() == 0) L_.Fail(plants, "expected at least one plant, got an empty list");
    for (std::size_t k = 0; k < plants.node.size(); ++k) {
      Src item{plants.node[k], Index("plants", k), 0};
      item.line = L_.Line(item.node, plants.line);  // a null from a --set names the --set
      ParsePlantItem(item, spec, out);
    }

    Rec("plants", plants);
    if (auto c = L_.Get(top, "channel")) ParseChannel(*c, spec);
    // The range rules are ScenarioSpec::Validate's alone; its error names the key path of the
    // spec, which the locations recorded while reading turn into the file, line and written key.
    out.locations = loc_;
    try {
      spec.Validate();
    } catch (const InputError& e) {
      throw InputError(LocateError(loc_, L_.file(), e));
    }
    return out;
  }

  // One entry of the plants list: a plant, or {generate: {...}}.
  void ParsePlantItem(const Src& item, rl::ScenarioSpec& spec, LoadedScenario& out) {
    if (!item.node.IsMap())
      L_.Fail(item, "expected a plant (a map with name, model, ...) or a generate entry, got " + Describe(item.node));
    bool is_generate = false;
    for (auto it = item.node.begin(); it != item.node.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == "generate") is_generate = true;
    if (!is_generate) {
      const MapView entry = L_.ReadMap(item, nullptr);
      AddPlant(entry, item, Gen{}, spec, out);
      return;
    }
    const MapView wrapper = L_.ReadMap(item, nullptr);
    for (const Entry& e : wrapper.entries)
      if (e.key != "generate")
        L_.Fail(e.key_line, Join(item.path, e.key),
                "unknown key '" + OneLine(e.key, 40) + "' next to generate: a generate entry has only the key "
                "generate, put '" + OneLine(e.key, 40) + "' inside it");
    const Src body = L_.ValueOf(wrapper, *wrapper.Find("generate"));
    if (!body.node.IsMap())
      L_.Fail(body, "expected a map with count, name, model and plant keys, got " + Describe(body.node));
    const MapView gen = L_.ReadMap(body, nullptr);
    const Src count_src = L_.Require(gen, "count", "how many plants to generate");
    constexpr long long kMaxCount = 100000;
    const int count = static_cast<int>(L_.Integer(count_src, 1, kMaxCount));
    for (int i = 0; i < count; ++i) AddPlant(gen, item, Gen{true, i, count}, spec, out);
  }

  // Resolves one plant from its entry (a plant map, or a generate map for plant g.index).
  // Long (about 170 lines) because it reads one plant's keys in the order docs/scenario-format.md
  // lists them, each a few lines that record where the value was written; splitting it would pass
  // the entry, the generate context and the locations to every piece.
  void AddPlant(const MapView& entry, const Src& item, const Gen& g, rl::ScenarioSpec& spec, LoadedScenario& out) {
    // Name.
    const Src name_src = L_.Require(entry, "name", g.active ? "a name pattern such as \"p{i}\"" : "the plant's name");
    const Src picked = L_.Pick(name_src, g);
    if (picked.has_number) L_.Fail(name_src, "expected a string or {list: [names]}, got " + Describe(name_src.node));
    std::string name = L_.String(picked);
    if (name.empty()) L_.Fail(picked, "expected a non-empty name, got an empty string");
    if (g.active && !IsRuleMap(name_src.node)) {
      const std::string pattern = name;
      if (g.count > 1 && pattern.find("{i}") == std::string::npos)
        L_.Fail(name_src, "expected a name containing {i} (count is " + std::to_string(g.count) + "), got '" +
                              OneLine(pattern, 40) + "'");
      name.clear();
      for (std::size_t p = 0; p < pattern.size();) {
        if (pattern.compare(p, 3, "{i}") == 0) {
          name += std::to_string(g.index + 1);
          p += 3;
        } else {
          name += pattern[p++];
        }
      }
    }
    // A plant's name heads CSV columns (costs.csv, trajectory-*.csv): no separators, quotes or
    // control characters, and a bounded length.
    for (char c : name)
      if (c == ',' || c == '"' || c == '\'' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
        L_.Fail(picked, "expected a plant name without commas, quotes or control characters (it heads CSV columns), got '" +
                            OneLine(name, 40) + "'");
    if (name.size() > 64) L_.Fail(picked, "expected a plant name of at most 64 characters, got " + std::to_string(name.size()));
    if (const auto it = plant_path_.find(name); it != plant_path_.end())
      L_.Fail(picked, "expected a unique plant name, got '" + OneLine(name, 40) + "' again (first used by " +
                            it->second + " at " + L_.LineRef(out.plant_line.at(name)) + ")");

    // The key path of this plant in the spec, and where its entry (and each value) was written.
    const std::string at = "plants[" + std::to_string(spec.plants.size()) + "]";
    Rec(at, item);
    Rec(at + ".name", picked);

    // Model and its parameters.
    const Src model_src = Rec(at + ".model", L_.Require(entry, "model", "one of " + JoinList(kModels)));
    const std::string model = L_.OneOf(model_src, kModels);
    std::vector<std::string> allowed = {"name", "model"};
    if (g.active) allowed.insert(allowed.begin(), "count");
    const std::vector<std::string> params = ModelParameters(model);
    allowed.insert(allowed.end(), params.begin(), params.end());
    allowed.insert(allowed.end(), kPerPlantKeys.begin(), kPerPlantKeys.end());
    for (const Entry& e : entry.entries)
      if (std::find(allowed.begin(), allowed.end(), e.key) == allowed.end()) {
        const bool other_model = e.key == "alpha" || e.key == "beta" || e.key == "Ac" || e.key == "Bc" ||
                                 e.key == "g" || e.key == "length" || e.key == "mass" || e.key == "damping" ||
                                 e.key == "cart_mass" || e.key == "pole_mass" || e.key == "half_length" ||
                                 e.key == "states" || e.key == "inputs" || e.key == "params" || e.key == "f" ||
                                 e.key == "jacobian" || e.key == "operating_point";
        L_.Fail(e.key_line, Join(entry.path, e.key),
                "unknown key '" + OneLine(e.key, 40) + "'" +
                    (other_model ? " for model " + model + " (its parameters: " + JoinList(params) + ")"
                                 : ", expected one of " + JoinList(allowed)));
      }

    auto param = [&](const std::string& key) -> std::optional<Src> {
      auto s = L_.Get(entry, key);
      if (s) return Rec(at + "." + key, L_.Pick(*s, g));
      return std::nullopt;
    };
    std::shared_ptr<const plants::Plant> plant;
    try {
      if (model == "scalar") {
        const auto alpha = param("alpha");
        if (!alpha) L_.Fail(entry.line, Join(entry.path, "alpha"), "missing required key 'alpha' (dx/dt = alpha x + beta u, 1/s)");
        const double a = L_.Number(*alpha);
        const auto beta = param("beta");
        const double b = beta ? L_.Number(*beta) : 1.0;
        plant = std::make_shared<plants::ScalarPlant>(a, b);
      } else if (model == "linear") {
        const auto ac = param("Ac");
        if (!ac) L_.Fail(entry.line, Join(entry.path, "Ac"), "missing required key 'Ac' (n x n, list of rows)");
        const auto bc = param("Bc");
        if (!bc) L_.Fail(entry.line, Join(entry.path, "Bc"), "missing required key 'Bc' (n x q, list of rows)");
        const Matrix Ac = FullMatrix(*ac, "e.g. [[0, 1], [2, 0]]");
        if (Ac.rows() != Ac.cols()) L_.Fail(*ac, "expected a square matrix, got " + Size(Ac.rows(), Ac.cols()));
        const Matrix Bc = FullMatrix(*bc, "e.g. [[0], [1]]");
        if (Bc.rows() != Ac.rows())
          L_.Fail(*bc, "expected " + std::to_string(Ac.rows()) + " rows (as many as Ac), got " + std::to_string(Bc.rows()));
        plant = std::make_shared<plants::LinearPlant>(Ac, Bc);
      } else if (model == "pendulum") {
        plants::PendulumParams p;
        if (auto s = param("g")) p.g = L_.Number(*s);
        if (auto s = param("length")) p.length = L_.Number(*s);
        if (auto s = param("mass")) p.mass = L_.Number(*s);
        if (auto s = param("damping")) p.damping = L_.Number(*s);
        plant = std::make_shared<plants::PendulumPlant>(p);
      } else if (model == "expression") {
        plant = ExpressionPlantOf(entry, g, name);
      } else {
        plants::CartPoleParams p;
        if (auto s = param("g")) p.g = L_.Number(*s);
        if (auto s = param("cart_mass")) p.cart_mass = L_.Number(*s);
        if (auto s = param("pole_mass")) p.pole_mass = L_.Number(*s);
        if (auto s = param("half_length")) p.half_length = L_.Number(*s);
        plant = std::make_shared<plants::CartPolePlant>(p);
      }
    } catch (const InputError& e) {
      const std::string msg = e.what();
      if (L_.Located(msg)) throw;  // ours, already located
      if (!e.key_path().empty()) throw InputError(LocateError(loc_, L_.file(), e.Under(at)));  // a plant's own rule
      L_.Fail(model_src.line, entry.path, msg);
    }


    // Per-plant keys.
    rl::PlantSpec ps;
    ps.name = name;
    ps.plant = plant;
    const int n = plant->state_dim(), q = plant->input_dim();
    const std::string ctx_n = "plant '" + name + "' has " + std::to_string(n) + (n == 1 ? " state" : " states");
    const std::string ctx_q = "plant '" + name + "' has " + std::to_string(q) + (q == 1 ? " input" : " inputs");
    const std::string ctx_k = "q x n: plant '" + name + "' has " + std::to_string(q) + (q == 1 ? " input" : " inputs") +
                              " and " + std::to_string(n) + (n == 1 ? " state" : " states");

    // Finds a per-plant key on the plant, else in plant_defaults.
    auto lookup = [&](const std::string& key) -> std::optional<Src> {
      if (auto s = L_.Get(entry, key)) return L_.Pick(*s, g);
      if (has_defaults_) return L_.Get(defaults_, key);
      return std::nullopt;
    };
    auto square = [&](const std::string& key) -> Matrix {
      const auto s = lookup(key);
      if (!s) return Matrix::Identity(n, n);
      return L_.ReadMatrix(Rec(at + "." + key, *s), n, n, ctx_n);
    };
    ps.process_noise = square("process_noise");
    ps.initial_covariance = square("initial_state");
    ps.cost_Q = square("cost");
    if (const auto s = lookup("fading_rate")) ps.fading_rate = L_.Number(Rec(at + ".fading_rate", *s));
    if (const auto s = lookup("input_limits")) ps.input_limits = InputLimits(Rec(at + ".input_limits", *s), q, ctx_q);

    // Controller: {Q, R} (LQR weights) or {K} (a given gain). Q and R are looked up one by one:
    // the plant's own, else plant_defaults', else I. A K on the plant wins; a K in plant_defaults
    // applies to plants whose controller gives neither Q nor R.
    static const std::vector<std::string> ctrl_keys = {"Q", "R", "K"};
    auto controller = [&](const MapView& where, const Gen& gg) -> std::optional<MapView> {
      auto s = L_.Get(where, "controller");
      if (!s) return std::nullopt;
      const Src c = L_.Pick(*s, gg);
      MapView m = L_.ReadMap(c, &ctrl_keys, " (Q and R for an LQR gain, or K alone)");
      if (m.Find("K") && (m.Find("Q") || m.Find("R")))
        L_.Fail(m.Find("K")->key_line, Join(m.path, "K"),
                "expected either K (a given gain) or Q and R (LQR weights), got K together with " +
                    std::string(m.Find("Q") ? "Q" : "R"));
      return m;
    };
    const std::optional<MapView> own = controller(entry, g);
    const std::optional<MapView> def = has_defaults_ ? controller(defaults_, Gen{}) : std::nullopt;
    auto ctrl_get = [&](const std::optional<MapView>& m, const std::string& key, const Gen& gg) -> std::optional<Src> {
      if (!m) return std::nullopt;
      auto s = L_.Get(*m, key);
      if (s) return L_.Pick(*s, gg);
      return std::nullopt;
    };
    std::optional<Src> k_src = ctrl_get(own, "K", g);
    const bool own_lqr = own && (own->Find("Q") || own->Find("R"));
    if (!k_src && !own_lqr) k_src = ctrl_get(def, "K", Gen{});
    if (k_src) {
      ps.K = L_.ReadMatrix(Rec(at + ".controller.K", *k_src), q, n, ctx_k);
      ps.controller_Q = Matrix::Identity(n, n);  // unused with a given K
      ps.controller_R = Matrix::Identity(q, q);
    } else {
      std::optional<Src> qs = ctrl_get(own, "Q", g), rs = ctrl_get(own, "R", g);
      if (!qs) qs = ctrl_get(def, "Q", Gen{});
      if (!rs) rs = ctrl_get(def, "R", Gen{});
      ps.controller_Q = Matrix::Identity(n, n);
      ps.controller_R = Matrix::Identity(q, q);
      if (qs) ps.controller_Q = L_.ReadMatrix(Rec(at + ".controller.Q", *qs), n, n, ctx_n);
      if (rs) ps.controller_R = L_.ReadMatrix(Rec(at + ".controller.R", *rs), q, q, ctx_q);
    }

    plant_path_[name] = item.path;
    out.plant_line[name] = item.line;
    spec.plants.push_back(std::move(ps));
  }

  // channel: {fading, success, interference} (docs/channel-models.md), after the plants: the
  // per-plant values need m. Ranges are channel::Channel's (through ScenarioSpec::Validate).
  void ParseChannel(const Src& s, rl::ScenarioSpec& spec) {
    static const std::vector<std::string> keys = {"fading", "success", "interference", "delay", "channels"};
    const MapView top = L_.ReadMap(s, &keys);
    // The packet delay (control side, docs/model.md) and the number of orthogonal channels,
    // 1 <= N <= m (docs/scheduling.md).
    if (auto v = L_.Get(top, "delay")) spec.channel_delay = static_cast<int>(L_.Integer(Rec("channel.delay", *v), 0, 1));
    if (auto v = L_.Get(top, "channels")) {
      const long long n = L_.Integer(Rec("channel.channels", *v), 1, std::numeric_limits<int>::max());
      spec.channels = static_cast<int>(n);
    }
    const int m = static_cast<int>(spec.plants.size());
    channel::ChannelModel& c = spec.channel;
    // A number for every plant, or a list of m numbers.
    auto per_plant = [&](const Src& v, const std::string& key) {
      Rec(key, v);
      std::vector<double> out;
      if (v.node.IsSequence()) {
        if (static_cast<int>(v.node.size()) != m)
          L_.Fail(v, "expected a number or a list of " + std::to_string(m) + " numbers (one per plant), got a list of " +
                         std::to_string(v.node.size()));
        for (std::size_t i = 0; i < v.node.size(); ++i)
          out.push_back(L_.Number(Src{v.node[i], Index(v.path, i), L_.Line(v.node[i], v.line)}));
      } else {
        out.assign(m, L_.Number(v));
      }
      return out;
    };
    if (auto f = L_.Get(top, "fading")) {
      static const std::vector<std::string> fkeys = {"model", "rate", "correlation", "shadowing_db", "distance",
                                                     "path_loss_exponent"};
      const MapView fm = L_.ReadMap(*f, &fkeys);
      if (auto v = L_.Get(fm, "model"))
        c.fading = L_.OneOf(Rec("channel.fading.model", *v), {"iid-exponential", "gauss-markov"}) == "gauss-markov"
                       ? channel::FadingModel::kGaussMarkov
                       : channel::FadingModel::kIidExponential;
      if (auto v = L_.Get(fm, "rate")) {
        const std::vector<double> rates = per_plant(*v, "channel.fading.rate");
        for (int i = 0; i < m; ++i) {
          const std::string at = "plants[" + std::to_string(i) + "].fading_rate";
          if (loc_.count(at))
            L_.Fail(*v, "expected the fading rate in one place, got channel.fading.rate and the fading_rate of plant '" +
                            spec.plants[i].name + "' (" + loc_.at(at).where + ")");
          spec.plants[i].fading_rate = rates[i];
          Rec(at, *v);
        }
      }
      if (auto v = L_.Get(fm, "correlation")) {
        if (c.fading != channel::FadingModel::kGaussMarkov)
          L_.Fail(*v, "expected no correlation with model iid-exponential (set channel.fading.model: gauss-markov), got " +
                          Describe(v->node));
        c.correlation = per_plant(*v, "channel.fading.correlation");
      } else if (c.fading == channel::FadingModel::kGaussMarkov) {
        L_.Fail(fm.line, Join(fm.path, "correlation"),
                "missing required key 'correlation' (rho in [0, 1) of the Gauss-Markov gain, a number or one per plant)");
      }
      if (auto v = L_.Get(fm, "shadowing_db")) c.shadowing_db = L_.Number(Rec("channel.fading.shadowing_db", *v));
      if (auto v = L_.Get(fm, "distance")) c.distance = per_plant(*v, "channel.fading.distance");
      if (auto v = L_.Get(fm, "path_loss_exponent"))
        c.path_loss_exponent = L_.Number(Rec("channel.fading.path_loss_exponent", *v));
    }
    if (auto v = L_.Get(top, "success")) {
      static const std::vector<std::string> skeys = {"model", "threshold", "noise", "expression"};
      const MapView sm = L_.ReadMap(*v, &skeys);
      const Src model = L_.Require(sm, "model", "exponential, sinr-threshold or expression");
      const std::string law = L_.OneOf(Rec("channel.success.model", model), {"exponential", "sinr-threshold", "expression"});
      c.success = law == "sinr-threshold" ? channel::SuccessModel::kSinrThreshold
                  : law == "expression"   ? channel::SuccessModel::kExpression
                                          : channel::SuccessModel::kExponential;
      auto only = [&](const char* key, bool allowed) {
        if (const Entry* e = sm.Find(key); e && !allowed)
          L_.Fail(e->key_line, Join(sm.path, key), std::string("expected no ") + key + " with model " + law + ", got one");
      };
      only("threshold", c.success == channel::SuccessModel::kSinrThreshold);
      only("noise", c.success == channel::SuccessModel::kSinrThreshold);
      only("expression", c.success == channel::SuccessModel::kExpression);
      if (c.success == channel::SuccessModel::kSinrThreshold) {
        c.threshold = L_.Number(Rec("channel.success.threshold", L_.Require(sm, "threshold", "the SINR threshold gamma > 0")));
        c.noise = L_.Number(Rec("channel.success.noise", L_.Require(sm, "noise", "the noise power sigma2 >= 0")));
      }
      if (c.success == channel::SuccessModel::kExpression) {
        const Src e = Rec("channel.success.expression",
                          L_.Require(sm, "expression", "q(h, p, interference) in [0, 1], e.g. 1 - exp(-h*p/(1 + interference))"));
        if (!e.node.IsScalar()) L_.Fail(e, "expected an expression (a string), got " + Describe(e.node));
        c.expression = e.node.Scalar();
      }
    }
    if (auto v = L_.Get(top, "interference")) {
      static const std::vector<std::string> ikeys = {"gains", "layout"};
      const MapView im = L_.ReadMap(*v, &ikeys, " (gains: an m x m matrix, or layout: {area, seed})");
      Rec("channel.interference", *v);
      const auto gains = L_.Get(im, "gains");
      const auto layout = L_.Get(im, "layout");
      if (gains && layout) L_.Fail(*layout, "expected either gains or layout, got both");
      if (!gains && !layout) L_.Fail(*v, "expected gains (an m x m matrix) or layout ({area, seed}), got neither");
      if (gains) {
        const YamlReader::Written w = L_.ReadWritten(Rec("channel.interference.gains", *gains));
        if (w.kind != YamlReader::Written::kFull)
          L_.Fail(*gains, "expected an " + std::to_string(m) + " x " + std::to_string(m) +
                              " gain matrix as a list of rows, got " +
                              (w.kind == YamlReader::Written::kScalar ? "a single number" : "a flat list"));
        c.interference = w.value;
      } else {
        static const std::vector<std::string> lkeys = {"area", "seed"};
        const MapView lm = L_.ReadMap(*layout, &lkeys);
        const Src area_src = L_.Require(lm, "area", "the side of the square the transmitters are placed in");
        const double area = L_.Number(Rec("channel.interference.layout.area", area_src));
        if (!(area > 0 && area <= 1e6)) L_.Fail(area_src, "expected a side in (0, 1e6], got " + OneLine(area_src.node.Scalar(), 40));
        std::uint64_t seed = 1;
        if (auto sd = L_.Get(lm, "seed")) seed = L_.Seed(*sd);
        // Resolved here into gains (the resolved scenario writes them): G from the positions.
        const channel::Layout l = channel::MakeLayout(m, area, seed, c.distance);
        c.interference = channel::LayoutGains(l, c.path_loss_exponent);
        Rec("channel.interference.gains", *layout);
      }
    }
  }

  // model: expression. The YAML shapes are checked here; names, counts, syntax and values by
  // plants::ExpressionPlant, whose ExpressionError says which entry, so that it is reported at
  // that entry's line and key path.
  std::shared_ptr<const plants::Plant> ExpressionPlantOf(const MapView& entry, const Gen& g, const std::string& name) {
    plants::ExpressionModel m;
    struct Field {
      std::optional<Src> src;                 // the key's value
      std::vector<Src> items;                 // its entries (list items, map values)
      std::vector<std::vector<Src>> cells;    // entries of rows (Jacobian)
    };
    std::map<std::string, Field> where;
    auto item_of = [&](const Src& list, std::size_t i) {
      Src s{list.node[i], Index(list.path, i), 0};
      s.line = s.node.IsNull() ? list.line : L_.Line(s.node, list.line);
      return s;
    };
    auto list = [&](const Src& s, const std::string& what) {
      if (!s.node.IsSequence()) L_.Fail(s, "expected a list of " + what + ", got " + Describe(s.node));
    };
    // A list of names or expressions: scalars (numbers are expressions too).
    auto texts = [&](const Src& s, const std::string& what, std::vector<Src>& items) {
      list(s, what);
      std::vector<std::string> out;
      for (std::size_t i = 0; i < s.node.size(); ++i) {
        const Src it = item_of(s, i);
        if (!it.node.IsScalar()) L_.Fail(it, "expected a string, got " + Describe(it.node));
        out.push_back(it.node.Scalar());
        items.push_back(it);
      }
      return out;
    };
    auto numbers = [&](const Src& s, Field& fld) {
      list(s, "numbers");
      Vector v(static_cast<Eigen::Index>(s.node.size()));
      for (std::size_t i = 0; i < s.node.size(); ++i) {
        const Src it = item_of(s, i);
        v[static_cast<Eigen::Index>(i)] = L_.Number(it);
        fld.items.push_back(it);
      }
      return v;
    };

    const Src states = L_.Require(entry, "states", "the list of state names, e.g. [theta, omega]");
    where["states"].src = states;
    m.states = texts(states, "state names", where["states"].items);
    const Src inputs = L_.Require(entry, "inputs", "the list of input names, e.g. [torque]");
    where["inputs"].src = inputs;
    m.inputs = texts(inputs, "input names", where["inputs"].items);
    if (auto s = L_.Get(entry, "params")) {
      where["params"].src = *s;
      if (!s->node.IsNull()) {
        const MapView pm = L_.ReadMap(*s, nullptr);
        for (const Entry& e : pm.entries) {
          const Src v = L_.Pick(L_.ValueOf(pm, e), g);
          m.params.emplace_back(e.key, L_.Number(v));
          Src key = v;
          key.line = e.key_line;
          key.path = Join(s->path, e.key);
          where["params"].items.push_back(key);
        }
      }
    }
    const Src f = L_.Require(entry, "f", "one expression per state, dx/dt = f(states, inputs, params)");
    where["f"].src = f;
    m.f = texts(f, "expressions (one per state)", where["f"].items);
    if (f.node.size() == 0) L_.Fail(f, "expected one expression per state, got an empty list");
    if (auto s = L_.Get(entry, "jacobian")) {
      where["jacobian"].src = *s;
      static const std::vector<std::string> keys = {"dfdx", "dfdu"};
      const MapView jm = L_.ReadMap(*s, &keys, " (dfdx: n x n and dfdu: n x q lists of rows of expressions)");
      for (const std::string& key : keys) {
        const std::optional<Src> js = L_.Get(jm, key);
        if (!js) L_.Fail(jm.line, Join(jm.path, key), "missing required key '" + key + "' (both dfdx and dfdu are needed)");
        Field& fld = where["jacobian." + key];
        fld.src = *js;
        list(*js, "rows of expressions");
        if (js->node.size() == 0) L_.Fail(*js, "expected one row per state, got an empty list");
        auto& J = key == "dfdx" ? m.dfdx : m.dfdu;
        for (std::size_t r = 0; r < js->node.size(); ++r) {
          const Src row = item_of(*js, r);
          fld.items.push_back(row);
          fld.cells.emplace_back();
          J.push_back(texts(row, "expressions (a row of the Jacobian)", fld.cells.back()));
        }
      }
    }
    if (auto s = L_.Get(entry, "operating_point")) {
      where["operating_point"].src = *s;
      static const std::vector<std::string> keys = {"x", "u"};
      const MapView om = L_.ReadMap(*s, &keys, " (x: the states x*, u: the inputs u*)");
      if (auto x = L_.Get(om, "x")) {
        where["operating_point.x"].src = *x;
        m.x_op = numbers(*x, where["operating_point.x"]);
      }
      if (auto u = L_.Get(om, "u")) {
        where["operating_point.u"].src = *u;
        m.u_op = numbers(*u, where["operating_point.u"]);
      }
    }

    try {
      return std::make_shared<plants::ExpressionPlant>(std::move(m), name);
    } catch (const plants::ExpressionError& e) {
      // The most precise place we have: the cell, the item, the field, else the plant entry.
      Src at;
      at.line = entry.line;
      at.path = Join(entry.path, e.field());
      const auto it = where.find(e.field());
      if (it == where.end() && e.field().rfind("operating_point", 0) == 0) {
        if (const auto op = where.find("operating_point"); op != where.end() && op->second.src) at = *op->second.src;
      } else if (it != where.end() && it->second.src) {
        const Field& fld = it->second;
        at = *fld.src;
        const std::size_t r = static_cast<std::size_t>(e.row()), c = static_cast<std::size_t>(e.col());
        if (e.row() >= 0 && !fld.cells.empty() && r < fld.cells.size() && e.col() >= 0 && c < fld.cells[r].size())
          at = fld.cells[r][c];
        else if (e.row() >= 0 && r < fld.items.size())
          at = fld.items[r];
      }
      L_.Fail(at, e.what());
    }
  }

  // input_limits: [lo, hi] for every input, or one row [lo, hi] per input (q x 2).
  Matrix InputLimits(const Src& s, int q, const std::string& ctx_q) const {
    const YamlReader::Written w = L_.ReadWritten(s);
    const std::string want = "[lo, hi] or one row [lo, hi] per input (" + ctx_q + ")";
    if (w.kind == YamlReader::Written::kDiagonal && w.value.rows() == 2)
      return Matrix::Ones(q, 1) * w.value.col(0).transpose();
    if (w.kind == YamlReader::Written::kFull && w.value.rows() == q && w.value.cols() == 2) return w.value;
    L_.Fail(s, "expected " + want + ", got " +
                   (w.kind == YamlReader::Written::kScalar    ? std::string("a single number")
                    : w.kind == YamlReader::Written::kDiagonal ? "a list of " + std::to_string(w.value.rows()) + " numbers"
                                                               : "a " + Size(w.value.rows(), w.value.cols()) + " matrix"));
  }

  Matrix FullMatrix(const Src& s, const std::string& example) const {
    const YamlReader::Written w = L_.ReadWritten(s);
    if (w.kind != YamlReader::Written::kFull)
      L_.Fail(s, "expected a matrix as a list of rows (" + example + "), got " +
                     (w.kind == YamlReader::Written::kScalar ? "a single number" : "a flat list"));
    return w.value;
  }

  const YamlReader& L_;
  MapView defaults_;
  bool has_defaults_ = false;
  std::map<std::string, SourceLocation> loc_;  // spec key path -> where its value was written

  // Records where the spec's value `key` was written (for LocateError) and returns `s`.
  const Src& Rec(const std::string& key, const Src& s) {
    loc_[key] = {L_.WhereLine(s.line), s.path};
    return s;
  }
  std::map<std::string, std::string> plant_path_;  // plant name -> "plants[k]"
};

}  // namespace

LoadedScenario ParseScenarioTree(const YAML::Node& root, const YamlReader& reader) {
  return ScenarioParser(reader).Parse(root);
}

}  // namespace wcs::formats

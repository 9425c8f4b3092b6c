#include "wcs/formats/learner_section.h"

#include <functional>
#include <set>
#include <sstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "wcs/common/check.h"
#include "wcs/formats/output.h"

namespace wcs::formats {

using rl::LearnerSpec;

namespace {

class LearnerParser {
 public:
  // `where` gives "FILE:LINE" (or "--set ...") for a node.
  explicit LearnerParser(std::function<std::string(const YAML::Node&)> where) : where_(std::move(where)) {}

  [[noreturn]] void Fail(const YAML::Node& n, const std::string& key, const std::string& msg) const {
    std::ostringstream os;
    os << where_(n) << ": learner" << (key.empty() ? "" : ".") << key << ": " << msg;
    throw InputError(os.str());
  }

  double Number(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected a number");
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(n, key, "expected a number, got '" + n.Scalar() + "'");
    }
  }
  int Integer(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected an integer");
    try {
      return n.as<int>();
    } catch (const YAML::Exception&) {
      Fail(n, key, "expected an integer, got '" + n.Scalar() + "'");
    }
  }
  bool Bool(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected true or false");
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(n, key, "expected true or false, got '" + n.Scalar() + "'");
    }
  }
  std::string Choice(const YAML::Node& n, const std::string& key, const std::set<std::string>& options) const {
    std::string all;
    for (const auto& o : options) all += (all.empty() ? "" : ", ") + o;
    if (!n.IsScalar() || !options.count(n.Scalar()))
      Fail(n, key, "expected one of " + all + (n.IsScalar() ? ", got '" + n.Scalar() + "'" : ""));
    return n.Scalar();
  }
  std::pair<double, double> Pair(const YAML::Node& n, const std::string& key) const {
    if (n.IsScalar()) {
      const double v = Number(n, key);
      return {v, v};
    }
    if (!n.IsSequence() || n.size() != 2) Fail(n, key, "expected a number or a list [initial, final]");
    return {Number(n[0], key + "[0]"), Number(n[1], key + "[1]")};
  }

  void Parse(const YAML::Node& root, LearnerSpec* s) const {
    if (!root.IsMap()) Fail(root, "", "expected a map of learner options");
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      const YAML::Node& v = kv.second;
      if (key == "iterations") s->train.iterations = Integer(v, key);
      else if (key == "episodes") s->train.episodes = Integer(v, key);
      else if (key == "horizon") {
        if (v.IsScalar() && (v.Scalar() == "test" || v.Scalar() == "train")) {
          s->horizon_is_test = v.Scalar() == "test";
          s->train.horizon = 0;
        } else {
          s->train.horizon = Integer(v, key);
          s->horizon_is_test = false;
          if (s->train.horizon <= 0) Fail(v, key, "expected test, train or a positive integer");
        }
      } else if (key == "exploration_std") {
        std::tie(s->train.std_initial, s->train.std_final) = Pair(v, key);
      } else if (key == "learning_rate") {
        std::tie(s->train.learning_rate, s->train.final_learning_rate) = Pair(v, key);
      } else if (key == "initial_scale") {
        std::tie(s->train.initial_scale_min, s->train.initial_scale_max) = Pair(v, key);
      } else if (key == "returns") {
        s->train.returns = Choice(v, key, {"cost", "log-cost"}) == "cost" ? rl::ReturnKind::kCost : rl::ReturnKind::kLogCost;
      } else if (key == "state_scale_baseline") s->train.state_scale_baseline = Bool(v, key);
      else if (key == "normalise_advantages") s->train.normalise_advantages = Bool(v, key);
      else if (key == "discount_weighting") s->train.discount_weighting = Bool(v, key);
      else if (key == "grad_clip") s->train.grad_clip = Number(v, key);
      else if (key == "pretrain_iterations") s->train.pretrain_iterations = Integer(v, key);
      else if (key == "pretrain_learning_rate") s->train.pretrain_learning_rate = Number(v, key);
      else if (key == "policy") ParsePolicy(v, &s->policy);
      else
        Fail(kv.first, key,
             "unknown key (expected iterations, episodes, horizon, exploration_std, learning_rate, initial_scale, "
             "returns, state_scale_baseline, normalise_advantages, discount_weighting, grad_clip, "
             "pretrain_iterations, pretrain_learning_rate, policy)");
    }
    try {
      s->train.Validate();
      s->policy.Validate();
    } catch (const InputError& e) {
      Fail(root, "", e.what());
    }
  }

  void ParsePolicy(const YAML::Node& n, policy::LearnedPolicyConfig* c) const {
    if (!n.IsMap()) Fail(n, "policy", "expected a map");
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>();
      const std::string full = "policy." + key;
      const YAML::Node& v = kv.second;
      if (key == "architecture") {
        c->architecture = Choice(v, full, {"central", "per-plant"}) == "central" ? policy::Architecture::kCentral
                                                                                 : policy::Architecture::kPerPlant;
      } else if (key == "features") {
        c->features = Choice(v, full, {"raw", "scale-invariant"}) == "raw" ? policy::InputFeatures::kRaw
                                                                           : policy::InputFeatures::kScaleInvariant;
      } else if (key == "hidden") {
        if (!v.IsSequence() || v.size() == 0) Fail(v, full, "expected a list of layer sizes, e.g. [64, 64]");
        c->hidden.clear();
        for (std::size_t i = 0; i < v.size(); ++i) c->hidden.push_back(Integer(v[i], full));
      } else if (key == "embedding_dim") {
        c->embedding_dim = Integer(v, full);
      } else if (key == "unused_power_logit") {
        c->unused_power_logit = Bool(v, full);
      } else if (key == "precision") {
        c->precision = Choice(v, full, {"float64", "float32"}) == "float32" ? policy::MlpPrecision::kFloat32
                                                                          : policy::MlpPrecision::kFloat64;
      } else {
        Fail(kv.first, full,
             "unknown key (expected architecture, features, hidden, embedding_dim, unused_power_logit, precision)");
      }
    }
  }

 private:
  std::function<std::string(const YAML::Node&)> where_;
};

}  // namespace

LearnerSpec ParseLearner(const LoadedScenario& scenario, const LearnerSpec& base, bool apply) {
  LearnerSpec s = base;
  const YAML::Node& root = scenario.tree;
  if (!root.IsMap()) return s;
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (!it->first.IsScalar() || it->first.Scalar() != "learner") continue;
    LearnerSpec parsed = s;
    // A value without a line of its own (e.g. a merged map) is located by its key.
    const YAML::Node key = it->first;
    LearnerParser([&scenario, key](const YAML::Node& n) {
      const std::string w = LocateNode(scenario, n);
      return w == scenario.path ? LocateNode(scenario, key) : w;
    }).Parse(it->second, &parsed);
    if (apply) s = parsed;
  }
  return s;
}

std::string LearnerYaml(const LearnerSpec& s) {
  std::ostringstream os;
  const auto& t = s.train;
  os << "learner:\n"
     << "  iterations: " << t.iterations << "\n"
     << "  episodes: " << t.episodes << "\n"
     << "  horizon: " << (t.horizon > 0 ? std::to_string(t.horizon) : s.horizon_is_test ? "test" : "train") << "\n"
     << "  exploration_std: [" << FormatDouble(t.std_initial) << ", " << FormatDouble(t.std_final) << "]\n"
     << "  learning_rate: [" << FormatDouble(t.learning_rate) << ", " << FormatDouble(t.final_learning_rate) << "]\n"
     << "  initial_scale: [" << FormatDouble(t.initial_scale_min) << ", " << FormatDouble(t.initial_scale_max) << "]\n"
     << "  returns: " << rl::ToString(t.returns) << "\n"
     << "  state_scale_baseline: " << (t.state_scale_baseline ? "true" : "false") << "\n"
     << "  normalise_advantages: " << (t.normalise_advantages ? "true" : "false") << "\n"
     << "  discount_weighting: " << (t.discount_weighting ? "true" : "false") << "\n"
     << "  grad_clip: " << FormatDouble(t.grad_clip) << "\n"
     << "  pretrain_iterations: " << t.pretrain_iterations << "\n"
     << "  pretrain_learning_rate: " << FormatDouble(t.pretrain_learning_rate) << "\n"
     << "  policy:\n"
     << "    architecture: " << policy::ToString(s.policy.architecture) << "\n"
     << "    features: " << policy::ToString(s.policy.features) << "\n"
     << "    hidden: [";
  for (std::size_t i = 0; i < s.policy.hidden.size(); ++i) os << (i ? ", " : "") << s.policy.hidden[i];
  os << "]\n"
     << "    embedding_dim: " << s.policy.embedding_dim << "\n"
     << "    unused_power_logit: " << (s.policy.unused_power_logit ? "true" : "false") << "\n"
     << "    precision: " << policy::ToString(s.policy.precision) << "\n";
  return os.str();
}

}  // namespace wcs::formats

#include "wcs/formats/learner_section.h"

#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "formats/yaml_reader.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"

namespace wcs::formats {

using rl::LearnerSpec;

namespace {

// The learner section through the typed YAML reader of every wcs file (formats/yaml_reader.h):
// the same syntax rules, one-line messages and provenance (base files, --set) as the rest of
// the scenario file.
class LearnerReader {
 public:
  LearnerReader(const YamlReader& reader, const rl::ScenarioSpec& spec)
      : R_(reader), p_max_(spec.p_max), m_(static_cast<int>(spec.plants.size())), channels_(spec.channels) {}

  void Parse(const Src& root, LearnerSpec* s) const {
    static const std::vector<std::string> keys = {
        "iterations", "episodes", "horizon", "exploration_std", "learning_rate", "initial_scale", "returns",
        "state_scale_baseline", "normalise_advantages", "baseline", "discount_weighting", "grad_clip", "pretrain_iterations",
        "pretrain_learning_rate", "policy", "algorithm", "gae_lambda", "critic_hidden", "critic_learning_rate",
        "critic_epochs", "critic_minibatches", "ppo_epochs", "ppo_minibatches", "ppo_clip", "constraint"};
    if (!root.node.IsMap()) R_.Fail(root, "expected a map of learner options, got " + Describe(root.node));
    std::optional<Src> constraint;  // the average_power value, if the section sets one
    const YamlReader::MapView m = R_.ReadMap(root, &keys);
    for (const Entry& e : m.entries) {
      const Src v = R_.ValueOf(m, e);
      const std::string& key = e.key;
      if (key == "iterations") s->train.iterations = Int(v, 10000000);
      else if (key == "episodes") s->train.episodes = Int(v, 10000000);
      else if (key == "horizon") {
        if (v.node.IsScalar() && (v.node.Scalar() == "test" || v.node.Scalar() == "train")) {
          s->horizon_is_test = v.node.Scalar() == "test";
          s->train.horizon = 0;
        } else {
          if (!v.node.IsScalar()) R_.Fail(v, "expected test, train or a positive integer, got " + Describe(v.node));
          s->train.horizon = Int(v, 1000000);
          s->horizon_is_test = false;
          if (s->train.horizon <= 0) R_.Fail(v, "expected test, train or a positive integer, got " + v.node.Scalar());
        }
      } else if (key == "exploration_std") {
        std::tie(s->train.std_initial, s->train.std_final) = Pair(v);
      } else if (key == "learning_rate") {
        std::tie(s->train.learning_rate, s->train.final_learning_rate) = Pair(v);
      } else if (key == "initial_scale") {
        std::tie(s->train.initial_scale_min, s->train.initial_scale_max) = Pair(v);
      } else if (key == "returns") {
        const std::string r = R_.OneOf(v, {"cost", "log-cost", "scaled-cost"});
        s->train.returns = r == "cost"          ? rl::ReturnKind::kCost
                           : r == "scaled-cost" ? rl::ReturnKind::kScaledCost
                                                : rl::ReturnKind::kLogCost;
      } else if (key == "state_scale_baseline") s->train.state_scale_baseline = R_.Bool(v);
      else if (key == "normalise_advantages") s->train.normalise_advantages = R_.Bool(v);
      else if (key == "baseline")
        s->train.baseline = R_.OneOf(v, {"batch", "paired"}) == "paired" ? rl::Baseline::kPaired : rl::Baseline::kBatch;
      else if (key == "discount_weighting") s->train.discount_weighting = R_.Bool(v);
      else if (key == "grad_clip") s->train.grad_clip = R_.Number(v);
      else if (key == "pretrain_iterations") s->train.pretrain_iterations = Int(v, 10000000);
      else if (key == "pretrain_learning_rate") s->train.pretrain_learning_rate = R_.Number(v);
      else if (key == "algorithm") {
        const std::string a = R_.OneOf(v, {"reinforce", "actor-critic", "ppo"});
        s->train.ac.algorithm = a == "reinforce" ? rl::Algorithm::kReinforce
                                : a == "ppo"     ? rl::Algorithm::kPpo
                                                 : rl::Algorithm::kActorCritic;
      } else if (key == "gae_lambda") s->train.ac.gae_lambda = R_.Number(v);
      else if (key == "critic_hidden") s->train.ac.critic_hidden = Sizes(v);
      else if (key == "critic_learning_rate") s->train.ac.critic_learning_rate = R_.Number(v);
      else if (key == "critic_epochs") s->train.ac.critic_epochs = Int(v, 1000);
      else if (key == "critic_minibatches") s->train.ac.critic_minibatches = Int(v, 100000);
      else if (key == "ppo_epochs") s->train.ac.ppo_epochs = Int(v, 1000);
      else if (key == "ppo_minibatches") s->train.ac.ppo_minibatches = Int(v, 100000);
      else if (key == "ppo_clip") s->train.ac.ppo_clip = R_.Number(v);
      else if (key == "constraint") constraint = ParseConstraint(v, &s->train);
      else ParsePolicy(v, &s->policy);  // "policy": ReadMap allowed no other key
    }
    // Spending less than p_max takes the unused-power logit.
    if (constraint && s->train.average_power < p_max_ && !s->policy.unused_power_logit)
      R_.Fail(*constraint, "expected >= power_budget " + FormatDouble(p_max_) +
                               " unless learner.policy.unused_power_logit is true (the policy spends all of p_max otherwise), got " +
                               FormatDouble(s->train.average_power));
    if (s->policy.head == policy::PolicyHead::kDirichlet) {
      // The Dirichlet head is not wired into PPO nor into the scheduling head.
      const Src head = HeadSource(m);
      if (s->train.ac.algorithm == rl::Algorithm::kPpo) {
        const Entry* a = m.Find("algorithm");
        R_.Fail(a ? R_.ValueOf(m, *a) : head,
                "expected reinforce or actor-critic with learner.policy.head = dirichlet (PPO's ratio is that of the "
                "Gaussian-softmax head), got ppo");
      }
      if (channels_ > 0 && channels_ < m_)
        R_.Fail(head, "expected gaussian-softmax with channel.channels = " + std::to_string(channels_) + " < m = " +
                          std::to_string(m_) + " (the scheduling head's power split is Gaussian-softmax), got dirichlet");
    }
    if (s->policy.head == policy::PolicyHead::kWaterFill && channels_ > 0 && channels_ < m_)
      R_.Fail(HeadSource(m), "expected gaussian-softmax with channel.channels = " + std::to_string(channels_) + " < m = " +
                                 std::to_string(m_) + " (the scheduling head's power split is Gaussian-softmax), got water-fill");
    try {
      s->train.Validate();
      s->policy.Validate();
    } catch (const InputError& e) {
      R_.Fail(Culprit(m, e.what()), e.what());
    }
  }

 private:
  // The entry a Validate message is about (the message names the option, e.g. "train.iterations
  // must be >= 0"), so that the error names the line or the --set that wrote it; the section
  // itself when the value was not written here (a default).
  Src Culprit(const YamlReader::MapView& m, const std::string& message) const {
    static const std::pair<const char*, const char*> kOptions[] = {
        {"train.iterations", "iterations"}, {"train.episodes", "episodes"}, {"train.horizon", "horizon"},
        {"learner.std_initial", "exploration_std"}, {"learner.learning_rate", "learning_rate"},
        {"learner.grad_clip", "grad_clip"}, {"learner.initial_scale", "initial_scale"},
        {"learner.pretrain_iterations", "pretrain_iterations"}, {"learner.pretrain_learning_rate", "pretrain_learning_rate"},
        {"learner.gae_lambda", "gae_lambda"}, {"learner.critic_hidden", "critic_hidden"},
        {"learner.critic_learning_rate", "critic_learning_rate"}, {"learner.critic_epochs", "critic_epochs"},
        {"learner.critic_minibatches", "critic_minibatches"}, {"learner.ppo_epochs", "ppo_epochs"},
        {"learner.ppo_minibatches", "ppo_minibatches"}, {"learner.ppo_clip", "ppo_clip"},
        {"policy.hidden", "policy.hidden"}, {"policy.embedding_dim", "policy.embedding_dim"},
        {"policy.unused_power_logit", "policy.unused_power_logit"}, {"policy.graph", "policy.graph"},
        {"policy.plant_growth", "policy.plant_growth"}, {"policy.time_input", "policy.time_input"},
        {"policy.log_fading", "policy.log_fading"}, {"policy.log_state", "policy.log_state"},
        {"policy.architecture", "policy.architecture"},
        {"learner.returns", "returns"}, {"learner.baseline", "baseline"}, {"learner.constraint.average_power", "constraint"}, {"learner.constraint.dual_step", "constraint"}};
    for (const auto& [said, key] : kOptions) {
      if (message.find(said) == std::string::npos) continue;
      const std::string k = key;
      if (k.rfind("policy.", 0) != 0) {
        if (const Entry* e = m.Find(k)) return R_.ValueOf(m, *e);
        break;
      }
      const Entry* pe = m.Find("policy");
      if (!pe) break;
      const Src pv = R_.ValueOf(m, *pe);
      const YamlReader::MapView pm = R_.ReadMap(pv, nullptr);
      if (const Entry* e = pm.Find(k.substr(7))) return R_.ValueOf(pm, *e);
      return pv;
    }
    return Src{m.node, m.path, m.line};
  }

  // The learner.policy.head value (or the section when a base set it).
  Src HeadSource(const YamlReader::MapView& m) const {
    if (const Entry* pe = m.Find("policy")) {
      const Src pv = R_.ValueOf(m, *pe);
      const YamlReader::MapView pm = R_.ReadMap(pv, nullptr);
      if (const Entry* e = pm.Find("head")) return R_.ValueOf(pm, *e);
      return pv;
    }
    return Src{m.node, m.path, m.line};
  }

  // An int; `cap` (docs/reliability.md) bounds sizes that drive memory or time.
  int Int(const Src& v, long long cap = std::numeric_limits<int>::max()) const {
    const long long n = R_.Integer(v, std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
    if (n > cap) R_.Fail(v, "expected an integer <= " + std::to_string(cap) + " (the cap of " + v.path + "), got " + std::to_string(n));
    return static_cast<int>(n);
  }

  // A non-empty list of layer sizes.
  std::vector<int> Sizes(const Src& x) const {
    if (!x.node.IsSequence() || x.node.size() == 0)
      R_.Fail(x, "expected a list of layer sizes, e.g. [64, 64], got " + Describe(x.node));
    std::vector<int> out;
    for (std::size_t i = 0; i < x.node.size(); ++i)
      out.push_back(Int(Src{x.node[i], Index(x.path, i), R_.Line(x.node[i], x.line)}));
    return out;
  }

  // A number (initial = final) or a list [initial, final].
  std::pair<double, double> Pair(const Src& v) const {
    if (v.node.IsScalar()) {
      const double x = R_.Number(v);
      return {x, x};
    }
    if (!v.node.IsSequence() || v.node.size() != 2)
      R_.Fail(v, "expected a number or a list [initial, final], got " + Describe(v.node));
    const Src a{v.node[0], Index(v.path, 0), R_.Line(v.node[0], v.line)};
    const Src b{v.node[1], Index(v.path, 1), R_.Line(v.node[1], v.line)};
    return {R_.Number(a), R_.Number(b)};
  }

  // constraint: {average_power: P_avg, dual_step: eta}; both keys required. Returns the source of
  // average_power.
  Src ParseConstraint(const Src& v, rl::TrainOptions* t) const {
    static const std::vector<std::string> keys = {"average_power", "dual_step"};
    const YamlReader::MapView m = R_.ReadMap(v, &keys);
    const Entry* a = m.Find("average_power");
    const Entry* d = m.Find("dual_step");
    if (!a || !d) R_.Fail(v, std::string("expected {average_power: P_avg, dual_step: eta}, got no ") + (a ? "dual_step" : "average_power"));
    const Src av = R_.ValueOf(m, *a), dv = R_.ValueOf(m, *d);
    t->average_power = R_.Number(av);
    t->dual_step = R_.Number(dv);
    if (!(t->average_power > 0)) R_.Fail(av, "expected a number > 0, got " + FormatDouble(t->average_power));
    if (!(t->dual_step > 0)) R_.Fail(dv, "expected a number > 0, got " + FormatDouble(t->dual_step));
    return av;
  }

  void ParsePolicy(const Src& v, policy::LearnedPolicyConfig* c) const {
    static const std::vector<std::string> keys = {"architecture", "features", "hidden", "embedding_dim",
                                                  "unused_power_logit", "precision", "head", "graph",
                                                  "plant_growth", "time_input", "log_fading", "log_state"};
    const YamlReader::MapView m = R_.ReadMap(v, &keys);
    for (const Entry& e : m.entries) {
      const Src x = R_.ValueOf(m, e);
      if (e.key == "architecture") {
        policy::ParseArchitecture(R_.OneOf(x, {"central", "per-plant", "deep-set"}), &c->architecture);
      } else if (e.key == "features") {
        c->features = R_.OneOf(x, {"raw", "scale-invariant"}) == "raw" ? policy::InputFeatures::kRaw
                                                                       : policy::InputFeatures::kScaleInvariant;
      } else if (e.key == "hidden") {
        if (!x.node.IsSequence() || x.node.size() == 0)
          R_.Fail(x, "expected a list of layer sizes, e.g. [64, 64], got " + Describe(x.node));
        c->hidden.clear();
        for (std::size_t i = 0; i < x.node.size(); ++i)
          c->hidden.push_back(Int(Src{x.node[i], Index(x.path, i), R_.Line(x.node[i], x.line)}));
      } else if (e.key == "embedding_dim") {
        c->embedding_dim = Int(x);
      } else if (e.key == "unused_power_logit") {
        c->unused_power_logit = R_.Bool(x);
      } else if (e.key == "head") {
        policy::ParsePolicyHead(R_.OneOf(x, {"gaussian-softmax", "dirichlet", "water-fill"}), &c->head);
      } else if (e.key == "plant_growth") {
        c->plant_growth = R_.Bool(x);
      } else if (e.key == "time_input") {
        c->time_input = R_.Bool(x);
      } else if (e.key == "log_fading") {
        c->log_fading = R_.Bool(x);
      } else if (e.key == "log_state") {
        c->log_state = R_.Bool(x);
      } else if (e.key == "graph") {
        c->interference_graph = R_.OneOf(x, {"none", "interference"}) == "interference";
      } else {
        c->precision = R_.OneOf(x, {"float32", "float64"}) == "float32" ? policy::MlpPrecision::kFloat32
                                                                       : policy::MlpPrecision::kFloat64;
      }
    }
  }

  const YamlReader& R_;
  double p_max_;
  int m_ = 0, channels_ = 0;
};

}  // namespace

LearnerSpec ParseLearner(const LoadedScenario& scenario, const LearnerSpec& base, bool apply) {
  LearnerSpec s = base;
  const YAML::Node& root = scenario.tree;
  if (!root.IsMap()) return s;
  const YamlReader reader(scenario.path, scenario.sources.get());
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (!it->first.IsScalar() || it->first.Scalar() != "learner") continue;
    LearnerSpec parsed = s;
    // Errors about the value name the key's line (a block map starts on a later line).
    LearnerReader(reader, scenario.spec).Parse(Src{it->second, "learner", reader.Line(it->first, 0)}, &parsed);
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
     << (t.baseline == rl::Baseline::kPaired ? "  baseline: paired\n" : "")
     << "  discount_weighting: " << (t.discount_weighting ? "true" : "false") << "\n"
     << "  grad_clip: " << FormatDouble(t.grad_clip) << "\n"
     << "  pretrain_iterations: " << t.pretrain_iterations << "\n"
     << "  pretrain_learning_rate: " << FormatDouble(t.pretrain_learning_rate) << "\n";
  // The actor-critic and PPO keys only when used, so REINFORCE runs write what they always did.
  if (t.ac.algorithm != rl::Algorithm::kReinforce) {
    os << "  algorithm: " << rl::ToString(t.ac.algorithm) << "\n"
       << "  gae_lambda: " << FormatDouble(t.ac.gae_lambda) << "\n"
       << "  critic_hidden: [";
    for (std::size_t i = 0; i < t.ac.critic_hidden.size(); ++i) os << (i ? ", " : "") << t.ac.critic_hidden[i];
    os << "]\n"
       << "  critic_learning_rate: " << FormatDouble(t.ac.critic_learning_rate) << "\n"
       << "  critic_epochs: " << t.ac.critic_epochs << "\n"
       << "  critic_minibatches: " << t.ac.critic_minibatches << "\n";
    if (t.ac.algorithm == rl::Algorithm::kPpo)
      os << "  ppo_epochs: " << t.ac.ppo_epochs << "\n"
         << "  ppo_minibatches: " << t.ac.ppo_minibatches << "\n"
         << "  ppo_clip: " << FormatDouble(t.ac.ppo_clip) << "\n";
  }
  os << "  policy:\n"
     << "    architecture: " << policy::ToString(s.policy.architecture) << "\n"
     << "    features: " << policy::ToString(s.policy.features) << "\n"
     << "    hidden: [";
  for (std::size_t i = 0; i < s.policy.hidden.size(); ++i) os << (i ? ", " : "") << s.policy.hidden[i];
  os << "]\n"
     << "    embedding_dim: " << s.policy.embedding_dim << "\n"
     << "    unused_power_logit: " << (s.policy.unused_power_logit ? "true" : "false") << "\n"
     << "    precision: " << policy::ToString(s.policy.precision) << "\n";
  // Only when not the default, so the section of a gaussian-softmax run is as before.
  if (s.policy.head != policy::PolicyHead::kGaussianSoftmax) os << "    head: " << policy::ToString(s.policy.head) << "\n";
  if (s.policy.interference_graph) os << "    graph: interference\n";  // only when set: sections as before
  if (s.policy.plant_growth) os << "    plant_growth: true\n";  // only when set: sections as before
  if (s.policy.time_input) os << "    time_input: true\n";      // only when set: sections as before
  if (s.policy.log_fading) os << "    log_fading: true\n";      // only when set: sections as before
  if (s.policy.log_state) os << "    log_state: true\n";        // only when set: sections as before
  if (t.average_power > 0)  // only when set: the section of a run without it is as before
    os << "  constraint:\n"
       << "    average_power: " << FormatDouble(t.average_power) << "\n"
       << "    dual_step: " << FormatDouble(t.dual_step) << "\n";
  return os.str();
}

}  // namespace wcs::formats

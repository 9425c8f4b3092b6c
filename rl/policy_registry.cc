#include "wcs/rl/policy_registry.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "wcs/common/check.h"
#include "wcs/policy/baselines.h"
#include "wcs/policy/dp_policy.h"
#include "wcs/policy/scheduling_baselines.h"

namespace wcs::rl {

namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

bool ValidName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  return std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '+';
  });
}

// "0.1/0.5" -> (0.1, 0.5): m powers >= 0 summing to at most p_max (to rounding).
Vector ParseFixedPowers(const System& s, const std::string& arg) {
  std::vector<double> v;
  std::size_t pos = 0;
  bool ok = true;
  while (ok && pos <= arg.size()) {
    const std::size_t end = std::min(arg.find('/', pos), arg.size());
    const std::string item = arg.substr(pos, end - pos);
    char* stop = nullptr;
    const double x = std::strtod(item.c_str(), &stop);
    ok = !item.empty() && stop == item.c_str() + item.size() && std::isfinite(x) && x >= 0;
    v.push_back(x);
    pos = end + 1;
  }
  double sum = 0;
  for (double x : v) sum += x;
  WCS_REQUIRE(ok && static_cast<int>(v.size()) == s.m() && sum <= s.spec().p_max * (1 + 1e-12),
              "--policy fixed:" << arg << ": expected " << s.m() << " powers >= 0 separated by '/', summing to at most p_max = "
                                << s.spec().p_max);
  const long long on = std::count_if(v.begin(), v.end(), [](double x) { return x > 0; });
  WCS_REQUIRE(!s.layout().scheduled() || on <= s.spec().channels,
              "--policy fixed:" << arg << ": expected at most channel.channels = " << s.spec().channels
                                << " powers > 0, got " << on);
  return Eigen::Map<const Vector>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// The baselines that give power to every plant refuse a scenario with fewer channels than plants
// (docs/scheduling.md): they would break the channel rule at every instant.
void RequireEveryPlantMayTransmit(const System& s, const char* policy) {
  WCS_REQUIRE(!s.layout().scheduled(),
              "--policy " << policy << ": expected a scenario where every plant may transmit (channel.channels absent or = m = "
                          << s.m() << "), got channel.channels = " << s.spec().channels
                          << "; use round-robin, largest-x-first or max-weight");
}

// The water-filling baselines maximise sum_i D_i (1 - exp(-h_i p_i)): the exponential success
// law's expected cost reduction given h (any fading process, path loss or shadowing: h is
// observed). Other success laws are refused (docs/channel-models.md).
void RequireExponentialLaw(const System& s, const char* policy) {
  const channel::SuccessModel law = s.channel().model().success;
  WCS_REQUIRE_AT("policy", law == channel::SuccessModel::kExponential,
                 policy << " water-fills for the exponential success law 1 - exp(-h p), got channel.success.model "
                        << channel::ToString(law) << "; use equal, control-aware or a learned policy");
}

void RegisterBuiltins(PolicyRegistry& r) {
  r.Register("equal", "p_max / m to every plant", [](const System& s) {
    RequireEveryPlantMayTransmit(s, "equal");
    return std::make_unique<policy::EqualPolicy>(s.layout());
  });
  r.Register("control-aware", "power proportional to each plant's observed distance from equilibrium",
             [](const System& s) {
               RequireEveryPlantMayTransmit(s, "control-aware");
               return std::make_unique<policy::ControlAwarePolicy>(s.layout());
             });
  r.Register("myopic-optimal", "model-based water-filling of the one-step expected cost reduction",
             [](const System& s) {
               RequireEveryPlantMayTransmit(s, "myopic-optimal");
               RequireExponentialLaw(s, "myopic-optimal");
               return std::make_unique<policy::MyopicOptimalPolicy>(MakeMyopicGain(s));
             });
  r.Register("round-robin", "channel.channels plants in turn, p_max / N each (all plants equally without channels)",
             [](const System& s) { return std::make_unique<policy::RoundRobinPolicy>(s.layout()); });
  r.Register("largest-x-first", "the N plants farthest from equilibrium, power split as control-aware among them",
             [](const System& s) { return std::make_unique<policy::LargestFirstPolicy>(s.layout()); });
  r.Register("max-weight", "the N plants of the largest h D (myopic gain), water-filling among them",
             [](const System& s) {
               RequireExponentialLaw(s, "max-weight");
               return std::make_unique<policy::MaxWeightPolicy>(MakeMyopicGain(s));
             });
  r.RegisterWithArgument("fixed", "the constant powers P1/P2/... (one per plant, sum at most p_max)",
                         [](const System& s, const std::string& arg) {
                           return std::make_unique<policy::FixedPolicy>(ParseFixedPowers(s, arg));
                         });
}

}  // namespace

PolicyRegistry& PolicyRegistry::Global() {
  static PolicyRegistry* registry = [] {
    auto* r = new PolicyRegistry;  // never destroyed: policies may be made until exit
    RegisterBuiltins(*r);
    return r;
  }();
  return *registry;
}

void PolicyRegistry::Register(const std::string& name, const std::string& summary, PolicyFactory factory) {
  WCS_REQUIRE(ValidName(name), "policy name '" << name
                                                << "': expected 1 to 64 letters, digits, '-', '_', '.' or '+'");
  WCS_REQUIRE(name != "learned", "policy name 'learned' is reserved for trained policies (--policy-file)");
  WCS_REQUIRE(factory != nullptr, "policy '" << name << "': no factory");
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Entry& e : entries_) WCS_REQUIRE(e.name != name, "policy '" << name << "' is registered already");
  entries_.push_back({name, summary, std::move(factory), nullptr});
}

void PolicyRegistry::RegisterWithArgument(const std::string& name, const std::string& summary,
                                          PolicyFactoryWithArgument factory) {
  WCS_REQUIRE(ValidName(name), "policy name '" << name
                                                << "': expected 1 to 64 letters, digits, '-', '_', '.' or '+'");
  WCS_REQUIRE(name != "learned", "policy name 'learned' is reserved for trained policies (--policy-file)");
  WCS_REQUIRE(factory != nullptr, "policy '" << name << "': no factory");
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Entry& e : entries_) WCS_REQUIRE(e.name != name, "policy '" << name << "' is registered already");
  entries_.push_back({name, summary, nullptr, std::move(factory)});
}

bool PolicyRegistry::Contains(const std::string& name) const {
  const std::size_t colon = name.find(':');
  const std::string base = name.substr(0, colon);
  const bool with_argument = colon != std::string::npos;
  if (with_argument && colon + 1 == name.size()) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Entry& e : entries_)
    if (e.name == base) return with_argument ? e.argument_factory != nullptr : e.factory != nullptr;
  return false;
}

std::vector<std::string> PolicyRegistry::Names() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> names;
  for (const Entry& e : entries_)
    if (e.factory) names.push_back(e.name);
  return names;
}

std::vector<std::string> PolicyRegistry::ArgumentNames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> names;
  for (const Entry& e : entries_)
    if (e.argument_factory) names.push_back(e.name + ":ARG");
  return names;
}

std::string PolicyRegistry::Summary(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Entry& e : entries_)
    if (e.name == name) return e.summary;
  return "";
}

std::unique_ptr<policy::AllocationPolicy> PolicyRegistry::Make(const std::string& name, const System& system) const {
  const std::size_t colon = name.find(':');
  const std::string base = name.substr(0, colon);
  PolicyFactory factory;
  PolicyFactoryWithArgument argument_factory;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Entry& e : entries_)
      if (e.name == base) {
        factory = e.factory;
        argument_factory = e.argument_factory;
      }
  }
  std::unique_ptr<policy::AllocationPolicy> p;
  if (colon == std::string::npos) {
    if (!factory) {
      if (argument_factory) throw InputError("policy '" + name + "': expected " + name + ":ARGUMENT");
      throw InputError("unknown policy '" + name + "': expected one of " + Join(Names()));
    }
    p = factory(system);
  } else {
    if (!argument_factory || colon + 1 == name.size())
      throw InputError("unknown policy '" + name + "': expected one of " + Join(Names()) +
                       (ArgumentNames().empty() ? "" : ", " + Join(ArgumentNames())));
    p = argument_factory(system, name.substr(colon + 1));
  }
  WCS_CHECK(p != nullptr, "policy '" << name << "': the factory returned no policy");
  WCS_CHECK(p->name() == base, "policy registered as '" << base << "' reports the name '" << p->name() << "'");
  return p;
}

std::vector<std::string> BuiltinPolicyNames() { return {"equal", "control-aware", "myopic-optimal"}; }

std::vector<std::string> SchedulingPolicyNames() { return {"round-robin", "largest-x-first", "max-weight"}; }

std::vector<std::string> DefaultPolicyNames(const System& system) {
  std::vector<std::string> names = system.layout().scheduled() ? SchedulingPolicyNames() : BuiltinPolicyNames();
  // The water-filling rules exist for the exponential success law only (RequireExponentialLaw).
  if (system.channel().model().success != channel::SuccessModel::kExponential)
    names.erase(std::remove_if(names.begin(), names.end(),
                               [](const std::string& n) { return n == "myopic-optimal" || n == "max-weight"; }),
                names.end());
  return names;
}

std::unique_ptr<policy::AllocationPolicy> MakePolicy(const std::string& name, const System& system) {
  return PolicyRegistry::Global().Make(name, system);
}

policy::MyopicGain MakeMyopicGain(const System& system) {
  std::vector<policy::MyopicPlant> plants;
  for (const PlantModel& pm : system.plants())
    plants.push_back(policy::MakeMyopicPlant(pm.discretisation.A, pm.discretisation.B, pm.K, pm.cost_Q));
  return policy::MyopicGain(system.layout(), std::move(plants));
}

std::string PolicyResultName(const std::string& name) { return name.substr(0, name.find(':')); }

std::vector<std::string> ParsePolicyList(const std::string& flag, const std::string& list,
                                         const PolicyRegistry& registry) {
  std::vector<std::string> names;
  std::string cur;
  auto add = [&] {
    while (!cur.empty() && cur.back() == ' ') cur.pop_back();
    WCS_REQUIRE(!cur.empty(), flag << ": expected a comma-separated list of policies (" << Join(registry.Names())
                                   << "), got an empty entry in '" << list << "'");
    std::vector<std::string> known = registry.Names(), with_argument = registry.ArgumentNames();
    known.insert(known.end(), with_argument.begin(), with_argument.end());
    WCS_REQUIRE(registry.Contains(cur), flag << ": unknown policy '" << cur << "', expected one of " << Join(known));
    for (const std::string& n : names)
      WCS_REQUIRE(PolicyResultName(n) != PolicyResultName(cur),
                  flag << ": policy '" << PolicyResultName(cur) << "' is listed twice");
    names.push_back(cur);
    cur.clear();
  };
  // After NAME: the rest of the entry (up to the next ',') is the argument, spaces kept.
  for (char c : list) {
    if (c == ',') add();
    else if (c != ' ' || cur.find(':') != std::string::npos) cur += c;
  }
  add();
  return names;
}

}  // namespace wcs::rl

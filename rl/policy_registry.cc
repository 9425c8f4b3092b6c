#include "wcs/rl/policy_registry.h"

#include <algorithm>
#include <cctype>

#include "wcs/common/check.h"
#include "wcs/policy/baselines.h"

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

void RegisterBuiltins(PolicyRegistry& r) {
  r.Register("equal", "p_max / m to every plant", [](const System& s) {
    return std::make_unique<policy::EqualPolicy>(s.layout());
  });
  r.Register("control-aware", "power proportional to each plant's observed distance from equilibrium",
             [](const System& s) { return std::make_unique<policy::ControlAwarePolicy>(s.layout()); });
  r.Register("myopic-optimal", "model-based water-filling of the one-step expected cost reduction",
             [](const System& s) { return std::make_unique<policy::MyopicOptimalPolicy>(MakeMyopicGain(s)); });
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
  entries_.push_back({name, summary, std::move(factory)});
}

bool PolicyRegistry::Contains(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Entry& e : entries_)
    if (e.name == name) return true;
  return false;
}

std::vector<std::string> PolicyRegistry::Names() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> names;
  for (const Entry& e : entries_) names.push_back(e.name);
  return names;
}

std::string PolicyRegistry::Summary(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Entry& e : entries_)
    if (e.name == name) return e.summary;
  return "";
}

std::unique_ptr<policy::AllocationPolicy> PolicyRegistry::Make(const std::string& name, const System& system) const {
  PolicyFactory factory;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Entry& e : entries_)
      if (e.name == name) factory = e.factory;
  }
  if (!factory) throw InputError("unknown policy '" + name + "': expected one of " + Join(Names()));
  std::unique_ptr<policy::AllocationPolicy> p = factory(system);
  WCS_CHECK(p != nullptr, "policy '" << name << "': the factory returned no policy");
  WCS_CHECK(p->name() == name, "policy registered as '" << name << "' reports the name '" << p->name() << "'");
  return p;
}

std::vector<std::string> BuiltinPolicyNames() { return {"equal", "control-aware", "myopic-optimal"}; }

std::unique_ptr<policy::AllocationPolicy> MakePolicy(const std::string& name, const System& system) {
  return PolicyRegistry::Global().Make(name, system);
}

policy::MyopicGain MakeMyopicGain(const System& system) {
  std::vector<policy::MyopicPlant> plants;
  for (const PlantModel& pm : system.plants())
    plants.push_back(policy::MakeMyopicPlant(pm.discretisation.A, pm.discretisation.B, pm.K, pm.cost_Q));
  return policy::MyopicGain(system.layout(), std::move(plants));
}

std::vector<std::string> ParsePolicyList(const std::string& flag, const std::string& list,
                                         const PolicyRegistry& registry) {
  std::vector<std::string> names;
  std::string cur;
  auto add = [&] {
    WCS_REQUIRE(!cur.empty(), flag << ": expected a comma-separated list of policies (" << Join(registry.Names())
                                   << "), got an empty entry in '" << list << "'");
    WCS_REQUIRE(registry.Contains(cur),
                flag << ": unknown policy '" << cur << "', expected one of " << Join(registry.Names()));
    WCS_REQUIRE(std::find(names.begin(), names.end(), cur) == names.end(),
                flag << ": policy '" << cur << "' is listed twice");
    names.push_back(cur);
    cur.clear();
  };
  for (char c : list) {
    if (c == ',') add();
    else if (c != ' ') cur += c;
  }
  add();
  return names;
}

}  // namespace wcs::rl

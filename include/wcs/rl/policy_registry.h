#pragma once
// Allocation policies by name: the built-in baselines and any a program registers, so that a
// policy of one's own runs wherever a built-in one does (wcs simulate / evaluate, sweeps, the
// linearisation study, and the library functions behind them). docs/library.md shows how.

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "wcs/policy/myopic_optimal.h"
#include "wcs/policy/policy.h"
#include "wcs/rl/environment.h"

namespace wcs::rl {

/// Makes a policy for a system. Called once per use (per command, sweep run, study), possibly
/// from several threads at once for different systems; the policy it returns must report the
/// name it was registered under.
using PolicyFactory = std::function<std::unique_ptr<policy::AllocationPolicy>(const System& system)>;
/// Makes a policy that takes an argument, used as NAME:ARGUMENT (dp:FILE); the policy it returns
/// must report NAME.
using PolicyFactoryWithArgument =
    std::function<std::unique_ptr<policy::AllocationPolicy>(const System& system, const std::string& argument)>;

class PolicyRegistry {
 public:
  /// An empty registry.
  PolicyRegistry() = default;
  /// The registry the command line and the studies use: the built-in policies (equal,
  /// control-aware, myopic-optimal) and whatever the program registers in it.
  static PolicyRegistry& Global();

  /// Adds a policy. `name` is what --policy, a sweep's policies: and the result files use:
  /// letters, digits and '-', '_', '.', '+', not "learned" (the name of trained policies), not one
  /// already registered. Throws wcs::InputError otherwise.
  void Register(const std::string& name, const std::string& summary, PolicyFactory factory);
  /// Adds a policy used as NAME:ARGUMENT (everything after the first ':' is the argument, e.g. a
  /// file name); same rules for `name`. Not listed by Names(), but by ArgumentNames().
  void RegisterWithArgument(const std::string& name, const std::string& summary, PolicyFactoryWithArgument factory);

  /// True for a registered name, and for NAME:ARGUMENT with NAME registered with an argument and a
  /// non-empty ARGUMENT.
  bool Contains(const std::string& name) const;
  /// Names in registration order (the built-ins first in Global()), without the policies that take
  /// an argument.
  std::vector<std::string> Names() const;
  /// The policies that take an argument, as "NAME:ARG" for help texts.
  std::vector<std::string> ArgumentNames() const;
  /// The one-line description given at registration.
  std::string Summary(const std::string& name) const;
  /// Makes the policy `name` for `system`; throws wcs::InputError naming the registered policies
  /// when there is none of that name.
  std::unique_ptr<policy::AllocationPolicy> Make(const std::string& name, const System& system) const;

 private:
  struct Entry {
    std::string name, summary;
    PolicyFactory factory;
    PolicyFactoryWithArgument argument_factory;
  };
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

/// "equal", "control-aware", "myopic-optimal": the built-in baselines, in that order. (The
/// scheduling baselines round-robin, largest-x-first and max-weight, registered after them, are
/// not in this list: it is the default of commands and sweeps, which stays as it was.)
std::vector<std::string> BuiltinPolicyNames();

/// "round-robin", "largest-x-first", "max-weight": the scheduling baselines (channel.channels < m).
std::vector<std::string> SchedulingPolicyNames();

/// The baselines a report compares with: SchedulingPolicyNames() when the system has fewer
/// channels than plants, else BuiltinPolicyNames(); without the water-filling rules
/// (myopic-optimal, max-weight) when the success law is not the exponential one.
std::vector<std::string> DefaultPolicyNames(const System& system);

/// PolicyRegistry::Global().Make(name, system).
std::unique_ptr<policy::AllocationPolicy> MakePolicy(const std::string& name, const System& system);

/// The myopic gains D_i of the system's plants, from their discretised (linearised) dynamics, LQR
/// gains and stage costs (policy::MyopicGain).
policy::MyopicGain MakeMyopicGain(const System& system);

/// The name a policy listed as `name` reports its results under: NAME for NAME:ARGUMENT.
std::string PolicyResultName(const std::string& name);

/// Splits "a,b,c" (spaces ignored) into policy names, each registered in `registry` (or
/// NAME:ARGUMENT) and none twice (by PolicyResultName); throws wcs::InputError naming `flag` and
/// the offending entry.
std::vector<std::string> ParsePolicyList(const std::string& flag, const std::string& list,
                                         const PolicyRegistry& registry = PolicyRegistry::Global());

}  // namespace wcs::rl

#pragma once
// dp-table.txt: the table of the dynamic-programming reference (`wcs dp --out DIR`), read by the
// `dp` allocation policy (`--policy dp:FILE`). Format in docs/optimality.md, "The table file".

#include <memory>
#include <string>
#include <vector>

#include "wcs/policy/dp_policy.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/policy_registry.h"

namespace wcs::formats {

/// Size cap of a table file.
inline constexpr std::size_t kMaxDpTableBytes = std::size_t{512} << 20;  // 512 MiB

/// The table as text (deterministic; every number in its shortest round-trip form).
std::string DpTableText(const policy::DpTable& table);

/// Parses table text; `path` names it in errors: wcs::InputError "PATH:LINE: KEY: expected ...,
/// got ..." for a malformed, truncated or oversized table.
policy::DpTable ParseDpTable(const std::string& text, const std::string& path);

/// Reads and parses the table file `path` for `system` (a regular file of at most
/// kMaxDpTableBytes). Throws wcs::InputError naming the file, line and key when the content is bad,
/// when the table was computed for another scenario (scenario_hash, formats::ScenarioHash) or the
/// system is one the dynamic program does not support.
std::shared_ptr<const policy::DpTable> LoadDpTable(const std::string& path, const rl::System& system);

/// For every entry dp:FILE of `policies` (names as rl::ParsePolicyList gives them): the table's
/// horizon must be the run's `horizon`. Throws wcs::InputError "FILE:LINE: horizon: ..." (the
/// policy is time-varying: its step t is the table's step t).
void CheckDpHorizons(const std::vector<std::string>& policies, int horizon);

/// Registers "dp" (used as dp:FILE) in `registry`: the policy::DpPolicy of the table FILE. Once
/// per registry; later calls do nothing.
void RegisterDpPolicy(rl::PolicyRegistry& registry);

}  // namespace wcs::formats

#pragma once
// The memory a run may use, checked before it allocates (docs/reliability.md, "Size caps").

#include <cstdint>
#include <string>

namespace wcs {

/// Bytes this process may use: the smaller of the machine's physical memory
/// (sysconf(_SC_PHYS_PAGES) x page size) and the cgroup v2 limit (/sys/fs/cgroup/memory.max)
/// when there is one.
std::uint64_t MachineMemoryBytes();

/// The soft address-space limit of this process (getrlimit(RLIMIT_AS), `ulimit -v`), in bytes;
/// 0 when there is none.
std::uint64_t AddressSpaceLimitBytes();

/// The smaller of MachineMemoryBytes() and AddressSpaceLimitBytes() (when there is one).
std::uint64_t UsableMemoryBytes();

/// Throws wcs::InputError "WHAT needs about X GiB of memory (PRODUCT), more than 80% of the Y
/// GiB of this machine; HINT" when `bytes` exceeds 80% of UsableMemoryBytes() (with "Y GiB this
/// process may use (its address-space limit RLIMIT_AS, ulimit -v)" when that limit is the smaller). `product` names the
/// sizes whose product is too large ("2000 episodes x 40 steps x 3 policies").
void RequireMemory(double bytes, const std::string& what, const std::string& product, const std::string& hint);

}  // namespace wcs

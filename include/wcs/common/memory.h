#pragma once
// The memory a run may use, checked before it allocates (docs/reliability.md, "Size caps").

#include <cstdint>
#include <string>

namespace wcs {

/// Bytes this process may use: the smaller of the machine's physical memory
/// (sysconf(_SC_PHYS_PAGES) x page size) and the cgroup v2 limit (/sys/fs/cgroup/memory.max)
/// when there is one.
std::uint64_t MachineMemoryBytes();

/// Throws wcs::InputError "WHAT needs about X GiB of memory (PRODUCT), more than the Y GiB of
/// this machine; HINT" when `bytes` exceeds 80% of MachineMemoryBytes(). `product` names the
/// sizes whose product is too large ("2000 episodes x 40 steps x 3 policies").
void RequireMemory(double bytes, const std::string& what, const std::string& product, const std::string& hint);

}  // namespace wcs

#include "wcs/common/memory.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "wcs/common/check.h"

namespace wcs {

std::uint64_t MachineMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  std::uint64_t bytes = pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page)
                                              : std::uint64_t{1} << 34;
  std::ifstream limit("/sys/fs/cgroup/memory.max");
  unsigned long long v = 0;
  if (limit >> v && v > 0 && v < bytes) bytes = v;  // "max" (no limit) does not read as a number
  return bytes;
}

std::uint64_t AddressSpaceLimitBytes() {
  struct rlimit rl {};
  if (::getrlimit(RLIMIT_AS, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return 0;
  return static_cast<std::uint64_t>(rl.rlim_cur);
}

std::uint64_t UsableMemoryBytes() {
  const std::uint64_t machine = MachineMemoryBytes(), as = AddressSpaceLimitBytes();
  return as > 0 && as < machine ? as : machine;
}

void RequireMemory(double bytes, const std::string& what, const std::string& product, const std::string& hint) {
  const std::uint64_t machine = MachineMemoryBytes(), as = AddressSpaceLimitBytes();
  const bool by_rlimit = as > 0 && as < machine;
  const double have = static_cast<double>(by_rlimit ? as : machine);
  if (!(bytes > 0.8 * have)) return;
  char need_text[32], have_text[32];
  std::snprintf(need_text, sizeof need_text, "%.3g", bytes / (1 << 30));
  std::snprintf(have_text, sizeof have_text, "%.3g", have / (1 << 30));
  throw InputError(what + " needs about " + need_text + " GiB of memory (" + product + "), more than 80% of the " +
                   have_text + (by_rlimit ? " GiB this process may use (its address-space limit RLIMIT_AS, ulimit -v)"
                                          : " GiB of this machine") + "; " + hint);
}

}  // namespace wcs

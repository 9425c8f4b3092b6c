#include "wcs/common/memory.h"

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

void RequireMemory(double bytes, const std::string& what, const std::string& product, const std::string& hint) {
  const double have = static_cast<double>(MachineMemoryBytes());
  if (!(bytes > 0.8 * have)) return;
  char need_text[32], have_text[32];
  std::snprintf(need_text, sizeof need_text, "%.3g", bytes / (1 << 30));
  std::snprintf(have_text, sizeof have_text, "%.3g", have / (1 << 30));
  throw InputError(what + " needs about " + need_text + " GiB of memory (" + product + "), more than 80% of the " +
                   have_text + " GiB of this machine; " + hint);
}

}  // namespace wcs

// libFuzzer target over the sweep-file reader: the input is written as a sweep file and read by
// LoadSweep (keys, grid/zip lists with aliases, set:/learner: maps, points). Bad input must end
// in wcs::InputError; anything else is a bug. Build with -DWCS_FUZZ=ON (clang); run with
// scripts/fuzz.sh SECONDS.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "wcs/common/check.h"
#include "wcs/formats/sweep_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("wcs-fuzz-sweep-" + std::to_string(::getpid()) + ".yaml")).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    wcs::formats::LoadSweep(path, {});
  } catch (const wcs::InputError&) {
  }
  return 0;
}

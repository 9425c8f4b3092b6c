#include "wcs/formats/output.h"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "wcs/common/check.h"

namespace wcs::formats {

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
  const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
  }
}

std::optional<std::string> TryReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream os;
  os << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return os.str();
}

std::string ReadTextFile(const std::string& path, const std::string& what) {
  std::optional<std::string> text = TryReadTextFile(path);
  if (!text) {
    const int error = errno;
    throw InputError(path + ": cannot open" + (what.empty() ? "" : " " + what) + ": " + std::strerror(error));
  }
  return std::move(*text);
}

void EnsureDirectory(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    WCS_REQUIRE(fs::is_directory(dir, ec), "--out: '" << dir << "' exists and is not a directory");
    return;
  }
  fs::create_directories(dir, ec);
  WCS_REQUIRE(!ec, "--out: cannot create directory '" << dir << "': " << ec.message());
}

void CheckOutputDirectory(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  WCS_REQUIRE(!dir.empty(), "--out: expected a directory name, got an empty string");
  WCS_REQUIRE(!fs::exists(dir, ec) || fs::is_directory(dir, ec),
              "--out: '" << dir << "' exists and is not a directory");
}

void CheckOutputDirectory(const std::string& dir, const std::vector<std::string>& files, bool force) {
  CheckOutputDirectory(dir);
  if (force) return;
  std::error_code ec;
  for (const std::string& f : files)
    WCS_REQUIRE(!std::filesystem::exists(dir + "/" + f, ec),
                "--out: '" << dir << "' already holds " << f << " from an earlier run; pass --force to overwrite it");
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace wcs::formats

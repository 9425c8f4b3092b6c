#include "wcs/formats/output.h"

#include <fcntl.h>
#include <sys/stat.h>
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

std::string FileKind(unsigned mode) {
  switch (mode & S_IFMT) {
    case S_IFREG: return "a regular file";
    case S_IFDIR: return "a directory";
    case S_IFIFO: return "a FIFO (named pipe)";
    case S_IFCHR: return "a character device";
    case S_IFBLK: return "a block device";
    case S_IFSOCK: return "a socket";
    default: return "a special file";
  }
}

std::optional<std::string> TryReadTextFile(const std::string& path, std::size_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;  // errno says why
  const auto cap = [&] {
    const std::size_t mib = max_bytes >> 20;
    return mib > 0 ? std::to_string(mib) + " MiB" : std::to_string(max_bytes) + " bytes";
  };
  WCS_REQUIRE(S_ISREG(st.st_mode), path << ": expected a regular file, got " << FileKind(st.st_mode));
  WCS_REQUIRE(static_cast<unsigned long long>(st.st_size) <= max_bytes,
              path << ": expected a file of at most " << cap() << " (the cap for this kind of file), got "
                   << (st.st_size >> 20) << " MiB");
  // O_NONBLOCK: should the path have become a FIFO since stat, open does not wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  struct stat fst {};
  if (::fstat(fd, &fst) != 0 || !S_ISREG(fst.st_mode)) {
    ::close(fd);
    throw InputError(path + ": expected a regular file, got " + FileKind(fst.st_mode));
  }
  std::string text;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      errno = error;
      return std::nullopt;
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > max_bytes) {  // a file that grows while it is read
      ::close(fd);
      throw InputError(path + ": expected a file of at most " + cap() + " (the cap for this kind of file), got more");
    }
  }
  ::close(fd);
  return text;
}

std::string ReadTextFile(const std::string& path, const std::string& what, std::size_t max_bytes) {
  std::optional<std::string> text = TryReadTextFile(path, max_bytes);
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

#include "wcs/formats/output.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdio.h>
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

OutputDirectory::OutputDirectory(std::string dir, bool staged) : dir_(std::move(dir)), staged_(staged) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path target(dir_);
  while (!target.empty() && !target.has_filename()) target = target.parent_path();  // "out/" -> "out"
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string name = target.filename().string();
  fs::create_directories(parent, ec);
  WCS_REQUIRE(!ec, "--out: cannot create directory '" << parent.string() << "': " << ec.message());
  const std::string lock = (parent / ("." + name + ".lock")).string();
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  WCS_REQUIRE(lock_fd_ >= 0, "--out: cannot create the lock file " << lock << ": " << std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw InputError("--out: '" + dir_ + "' is in use by another wcs run (it holds the lock " + lock +
                     "); wait for it to end or choose another --out");
  }
  if (!staged_) {
    EnsureDirectory(dir_);
    return;
  }
  staging_ = (parent / ("." + name + ".tmp-" + std::to_string(::getpid()))).string();
  fs::remove_all(staging_, ec);  // a stale one of a killed run with this pid
  if (fs::is_directory(dir_, ec)) {
    fs::copy(dir_, staging_, fs::copy_options::recursive | fs::copy_options::create_hard_links, ec);
    if (ec) {
      fs::remove_all(staging_, ec);
      fs::copy(dir_, staging_, fs::copy_options::recursive, ec);
    }
    WCS_REQUIRE(!ec, "--out: cannot stage the outputs beside '" << dir_ << "' in " << staging_ << ": " << ec.message());
  } else {
    fs::create_directory(staging_, ec);
    WCS_REQUIRE(!ec, "--out: cannot create " << staging_ << ": " << ec.message());
  }
}

OutputDirectory::~OutputDirectory() {
  if (staged_ && !committed_) {
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

void OutputDirectory::Commit() {
  if (!staged_ || committed_) return;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir_, ec)) {
    // One step: dir_ becomes the new folder, staging_ the old one.
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) != 0) {
      // A file system without RENAME_EXCHANGE: two renames, the old folder moved aside first.
      const std::string aside = staging_ + ".old";
      if (std::rename(dir_.c_str(), aside.c_str()) != 0)
        throw std::runtime_error("cannot replace " + dir_ + ": " + std::strerror(errno));
      if (std::rename(staging_.c_str(), dir_.c_str()) != 0) {
        const int error = errno;
        std::rename(aside.c_str(), dir_.c_str());
        throw std::runtime_error("cannot rename " + staging_ + " to " + dir_ + ": " + std::strerror(error));
      }
      fs::remove_all(aside, ec);
      committed_ = true;
      return;
    }
    committed_ = true;
    fs::remove_all(staging_, ec);  // the old contents
    return;
  }
  if (std::rename(staging_.c_str(), dir_.c_str()) != 0)
    throw std::runtime_error("cannot rename " + staging_ + " to " + dir_ + ": " + std::strerror(errno));
  committed_ = true;
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace wcs::formats

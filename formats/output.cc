#include "wcs/formats/output.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdio.h>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "wcs/common/check.h"

namespace wcs::formats {

namespace {

// Staging folders and the output folders they stand for (DisplayPath), of every OutputDirectory
// alive in this process (a sweep stages several runs at once, one per job).
std::mutex g_staging_mutex;
std::vector<std::pair<std::string, std::string>> g_staging;

void Register(const std::string& staging, const std::string& dir) {
  const std::lock_guard<std::mutex> lock(g_staging_mutex);
  g_staging.emplace_back(staging, dir);
}

void Unregister(const std::string& staging) {
  const std::lock_guard<std::mutex> lock(g_staging_mutex);
  for (auto it = g_staging.begin(); it != g_staging.end(); ++it)
    if (it->first == staging) {
      g_staging.erase(it);
      return;
    }
}

// Errors of the machine rather than of the input: a full disk, a quota, a size limit, I/O.
bool IsResourceError(int error) {
  return error == ENOSPC || error == EDQUOT || error == EFBIG || error == EIO || error == ENOMEM || error == EMLINK;
}

// Writes all of `content` to `fd`; false with errno set on failure.
bool WriteAll(int fd, const std::string& content) {
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    if (n == 0) {
      errno = ENOSPC;
      return false;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

WriteError::WriteError(const std::string& action, const std::string& path, int error)
    : std::runtime_error("cannot " + action + " " + DisplayPath(path) + ": " + std::strerror(error)), error_(error) {}

std::string DisplayPath(const std::string& path) {
  const std::lock_guard<std::mutex> lock(g_staging_mutex);
  for (const auto& [staging, dir] : g_staging)
    if (path.size() > staging.size() && path.compare(0, staging.size(), staging) == 0 && path[staging.size()] == '/')
      return dir + path.substr(staging.size());
  return path;
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw WriteError("write", path, errno);
  // Every step's return value: a full disk shows in write, fsync or close (NFS reports at close).
  bool ok = WriteAll(fd, content);
  int error = errno;
  if (ok && ::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) ok = false, error = errno;
  if (::close(fd) != 0 && ok && errno != EINTR) ok = false, error = errno;
  if (!ok) {
    ::unlink(tmp.c_str());
    throw WriteError("write", path, error);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    error = errno;
    ::unlink(tmp.c_str());
    throw WriteError("write (rename into place)", path, error);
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
  if (ec && IsResourceError(ec.value())) throw WriteError("create directory", dir, ec.value());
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

std::string BesidePath(const std::string& dir, const std::string& suffix) {
  namespace fs = std::filesystem;
  fs::path target(dir);
  while (!target.empty() && !target.has_filename()) target = target.parent_path();  // "out/" -> "out"
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  return (parent / ("." + target.filename().string() + suffix)).string();
}

FileLock::FileLock(const std::string& path, Mode mode, bool wait) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0 && IsResourceError(errno)) throw WriteError("create the lock file", path, errno);
  WCS_REQUIRE(fd >= 0, "cannot create the lock file " << path << ": " << std::strerror(errno));
  const int op = (mode == Mode::kExclusive ? LOCK_EX : LOCK_SH) | (wait ? 0 : LOCK_NB);
  int r;
  while ((r = ::flock(fd, op)) != 0 && errno == EINTR) {
  }
  if (r != 0 && errno != EWOULDBLOCK) {
    // A file system without locks (some cluster file systems mounted without flock): the run
    // goes on unprotected, and says so.
    std::fprintf(stderr, "wcs: warning: cannot lock %s (%s); runs into this folder are not kept apart\n", path.c_str(),
                 std::strerror(errno));
    r = 0;
  }
  if (r != 0) {
    ::close(fd);
    return;  // held() is false
  }
  fd_ = fd;
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

OutputDirectory::OutputDirectory(std::string dir, const OutputOptions& options) : dir_(std::move(dir)), options_(options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path parent = fs::path(BesidePath(dir_, "")).parent_path();
  fs::create_directories(parent, ec);
  if (ec && IsResourceError(ec.value())) throw WriteError("create directory", parent.string(), ec.value());
  WCS_REQUIRE(!ec, "--out: cannot create directory '" << parent.string() << "': " << ec.message());
  if (options_.lock) {
    const std::string lock = BesidePath(dir_, ".lock");
    lock_ = std::make_unique<FileLock>(lock, FileLock::Mode::kExclusive, /*wait=*/false);
    if (!lock_->held())
      throw InputError("--out: '" + dir_ + "' is in use by another wcs run (it holds the lock " + lock +
                       "); wait for it to end or choose another --out");
  }
  if (options_.staged) Stage();
}

void OutputDirectory::Stage() {
  namespace fs = std::filesystem;
  if (!staging_.empty()) return;
  std::error_code ec;
  // Stale staging folders of killed runs (.NAME.tmp-PID, .NAME.tmp-PID.old): the holder of the
  // folder's lock is its only writer, so none of them is in use.
  const std::string prefix = fs::path(BesidePath(dir_, ".tmp-")).filename().string();
  const fs::path parent = fs::path(BesidePath(dir_, "")).parent_path();
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const std::string name = entry.path().filename().string();
    // PREFIX + PID (+ ".old"), nothing else: not the staging folder of an --out that merely
    // starts with this one's name.
    std::size_t digits = prefix.size();
    while (digits < name.size() && name[digits] >= '0' && name[digits] <= '9') ++digits;
    const std::string rest = name.substr(std::min(digits, name.size()));
    if (name.compare(0, prefix.size(), prefix) == 0 && digits > prefix.size() && (rest.empty() || rest == ".old")) {
      std::error_code rm;
      fs::remove_all(entry.path(), rm);
    }
  }
  const std::string staging = BesidePath(dir_, ".tmp-" + std::to_string(::getpid()));
  ec.clear();
  auto fail = [&](const std::string& action, const std::string& path) {
    const int error = ec.value();
    std::error_code rm;
    fs::remove_all(staging, rm);
    if (IsResourceError(error)) throw WriteError(action, path, error);
    throw InputError("--out: cannot " + action + " " + path + ": " + ec.message());
  };
  if (options_.keep_files && fs::is_directory(dir_, ec)) {
    fs::copy(dir_, staging, fs::copy_options::recursive | fs::copy_options::create_hard_links, ec);
    if (ec) {
      std::error_code rm;
      fs::remove_all(staging, rm);
      ec.clear();
      fs::copy(dir_, staging, fs::copy_options::recursive, ec);
    }
    if (ec) fail("stage the outputs of '" + dir_ + "' in", staging);
  } else {
    ec.clear();
    fs::create_directory(staging, ec);
    if (ec) fail("create directory", staging);
  }
  staging_ = staging;
  Register(staging_, dir_);
}

void OutputDirectory::Discard() {
  if (staging_.empty()) return;
  Unregister(staging_);
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
  staging_.clear();
}

OutputDirectory::~OutputDirectory() { Discard(); }

void OutputDirectory::Commit() {
  if (staging_.empty()) return;
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string staging = staging_;
  if (fs::exists(dir_, ec)) {
    // One step: dir_ becomes the new folder, staging the old one.
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) != 0) {
      // A file system without RENAME_EXCHANGE: two renames, the old folder moved aside first.
      const std::string aside = staging + ".old";
      if (std::rename(dir_.c_str(), aside.c_str()) != 0) throw WriteError("replace", dir_, errno);
      if (std::rename(staging.c_str(), dir_.c_str()) != 0) {
        const int error = errno;
        std::rename(aside.c_str(), dir_.c_str());
        throw WriteError("rename the staged outputs into", dir_, error);
      }
      fs::remove_all(aside, ec);
    }
  } else if (std::rename(staging.c_str(), dir_.c_str()) != 0) {
    throw WriteError("rename the staged outputs into", dir_, errno);
  }
  Discard();  // after the exchange: the old contents
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace wcs::formats

#pragma once
// Files read and written whole: outputs written atomically, inputs read in one piece.

#include <cstddef>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace wcs::formats {

/// A failure to write an output that the input did not cause: a full disk (ENOSPC), a quota
/// (EDQUOT), a file-size limit (EFBIG), an I/O error. The CLI exits 1 with one line
/// "wcs CMD: failure: cannot write PATH: No space left on device". PATH is the file as the user
/// knows it: a file in a staging folder (OutputDirectory) is named by its place in the output
/// folder.
class WriteError : public std::runtime_error {
 public:
  /// "cannot ACTION PATH: strerror(error)", e.g. action "write", "create directory".
  WriteError(const std::string& action, const std::string& path, int error);
  int error() const { return error_; }

 private:
  int error_;
};

/// `path` with a staging folder's prefix replaced by the output folder it stands for
/// (OutputDirectory); other paths unchanged.
std::string DisplayPath(const std::string& path);

/// Writes `content` to `path` through a temporary file in the same directory (PATH.tmp.PID),
/// written, fsync'ed and closed with every return value checked, then renamed over `path`, so a
/// reader never sees a half-written file and a failed write leaves `path` as it was and no
/// temporary file. Throws WriteError.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// Size caps of the files wcs reads (docs/reliability.md), checked before and while reading.
/// YAML files: scenario files, their base: files and sweep files.
inline constexpr std::size_t kMaxYamlFileBytes = std::size_t{4} << 20;      // 4 MiB
/// Policy files (policy.json) and training checkpoints (checkpoint.json).
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t{256} << 20;    // 256 MiB
/// Small files of a results folder (a sweep's plan.json, row.csv, done, error.txt).
inline constexpr std::size_t kMaxSmallFileBytes = std::size_t{16} << 20;    // 16 MiB

/// The whole content of file `path`, byte for byte (no newline translation). std::nullopt, with
/// errno telling why, when it does not exist or cannot be opened: for files that may legitimately
/// be absent. Throws wcs::InputError "PATH: expected a regular file, got a directory" (a FIFO, a
/// device, a socket: never opened, so never blocks) and "PATH: expected a file of at most N MiB,
/// got more" when it holds more than `max_bytes` (read at most max_bytes + 1 bytes).
std::optional<std::string> TryReadTextFile(const std::string& path, std::size_t max_bytes = kMaxYamlFileBytes);

/// The whole content of file `path`, byte for byte. Throws wcs::InputError
/// "PATH: cannot open: REASON", or with `what` (e.g. "the policy file")
/// "PATH: cannot open WHAT: REASON", REASON the system's text for errno; and the errors of
/// TryReadTextFile.
std::string ReadTextFile(const std::string& path, const std::string& what = "", std::size_t max_bytes = kMaxYamlFileBytes);

/// "a directory", "a FIFO (named pipe)", "a character device", ... for the file type of `mode`.
std::string FileKind(unsigned mode);

/// Creates directory `dir` (and parents) if missing. Throws wcs::InputError if it exists as a
/// file or cannot be created.
void EnsureDirectory(const std::string& dir);

/// Checks, before any work, that `dir` can be used for output: it is a directory or does not
/// exist yet. Creates nothing. Throws wcs::InputError.
void CheckOutputDirectory(const std::string& dir);

/// CheckOutputDirectory(dir), and unless `force`, refuses a directory that already holds one of
/// `files` (results of an earlier run), naming it and --force. Throws wcs::InputError.
void CheckOutputDirectory(const std::string& dir, const std::vector<std::string>& files, bool force);

/// PARENT/.NAME + suffix for the folder `dir` = PARENT/NAME (a trailing slash ignored): the
/// files wcs keeps beside an output folder (".lock", ".tmp-PID", ".resume").
std::string BesidePath(const std::string& dir, const std::string& suffix);

/// An flock(2) on the file `path`, created if missing and never removed (removing it would let
/// two processes lock two different files), held until the object is destroyed or the process
/// ends, however it ends. Exclusive or shared; with `wait` false a lock another process holds in
/// a conflicting mode is not waited for: held() is false.
class FileLock {
 public:
  enum class Mode { kExclusive, kShared };
  FileLock(const std::string& path, Mode mode, bool wait);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  bool held() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

/// How an OutputDirectory is set up.
struct OutputOptions {
  /// Write into a staging folder, put in place by Commit(); false: path() is `dir` itself.
  bool staged = true;
  /// Take the exclusive lock BesidePath(dir, ".lock") for the object's lifetime; false: the
  /// caller guarantees that no other process writes `dir` (it holds a lock of its own).
  bool lock = true;
  /// The staging folder starts with hard links to the files `dir` holds, so that files of the
  /// folder that the run does not write are kept; false: it starts empty and the new folder
  /// replaces the old one whole.
  bool keep_files = true;
};

/// The output folder of one run (docs/reliability.md, "Whole outputs" and "Locks").
///
/// Lock (`lock`): an exclusive FileLock on PARENT/.NAME.lock, taken at construction; a second
/// run on the same folder is refused at once with wcs::InputError naming the lock.
///
/// Staging (`staged`, or Stage()): path() is a fresh folder PARENT/.NAME.tmp-PID (stale ones of
/// killed runs, .NAME.tmp-*, are removed first: the lock holder is the only writer); the run
/// writes there, and Commit() exchanges it with `dir` in one step (renameat2 RENAME_EXCHANGE; a
/// plain rename when `dir` does not exist yet) and removes the old contents. A run that fails
/// before Commit() leaves `dir` exactly as it was (the whole old result, or nothing) and its
/// staging folder is removed. Files in the staging folder that are hard links to `dir`'s must
/// be replaced (WriteFileAtomic, or unlinked first), never written in place.
class OutputDirectory {
 public:
  OutputDirectory(std::string dir, bool staged) : OutputDirectory(std::move(dir), OutputOptions{staged, true, true}) {}
  OutputDirectory(std::string dir, const OutputOptions& options);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  /// Where the run writes: the staging folder while staged, else `dir`.
  const std::string& path() const { return staging_.empty() ? dir_ : staging_; }
  /// Starts a staging folder (unstaged at construction, or again after Commit()). Throws
  /// WriteError (a full disk) or wcs::InputError.
  void Stage();
  /// Puts the staged outputs in place (no-op unstaged). Throws WriteError.
  void Commit();

 private:
  void Discard();
  std::string dir_, staging_;
  OutputOptions options_;
  std::unique_ptr<FileLock> lock_;
};

/// Formats a double so that it reads back exactly (shortest round-trip form, "inf"/"nan" kept).
std::string FormatDouble(double v);

}  // namespace wcs::formats

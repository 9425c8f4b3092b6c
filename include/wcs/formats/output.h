#pragma once
// Files read and written whole: outputs written atomically, inputs read in one piece.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace wcs::formats {

/// Writes `content` to `path` through a temporary file in the same directory, flushed and then
/// renamed over `path`, so a reader never sees a half-written file. Throws std::runtime_error.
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

/// The output folder of one run (docs/reliability.md, "Whole outputs" and "Locks").
///
/// Lock: an exclusive flock(2) on PARENT/.NAME.lock (created beside `dir` and kept: removing it
/// would let two runs lock different files), taken at construction and held until destruction;
/// a second run on the same folder is refused at once with wcs::InputError naming the lock.
///
/// Staging (`staged`): path() is a fresh folder PARENT/.NAME.tmp-PID that starts with hard links
/// to the files `dir` holds now; the run writes there, and Commit() exchanges it with `dir` in
/// one step (renameat2 RENAME_EXCHANGE; a plain rename when `dir` does not exist yet) and removes
/// the old contents. A run that fails before Commit() leaves `dir` exactly as it was (the whole
/// old result, or nothing) and its staging folder is removed. Unstaged, path() is `dir` itself.
class OutputDirectory {
 public:
  OutputDirectory(std::string dir, bool staged);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  /// Where the run writes.
  const std::string& path() const { return staged_ ? staging_ : dir_; }
  /// Puts the staged outputs in place (no-op unstaged). Throws std::runtime_error.
  void Commit();

 private:
  std::string dir_, staging_;
  bool staged_ = false, committed_ = false;
  int lock_fd_ = -1;
};

/// Formats a double so that it reads back exactly (shortest round-trip form, "inf"/"nan" kept).
std::string FormatDouble(double v);

}  // namespace wcs::formats

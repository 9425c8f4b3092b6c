#pragma once
// Files read and written whole: outputs written atomically, inputs read in one piece.

#include <optional>
#include <string>
#include <vector>

namespace wcs::formats {

/// Writes `content` to `path` through a temporary file in the same directory, flushed and then
/// renamed over `path`, so a reader never sees a half-written file. Throws std::runtime_error.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// The whole content of file `path`, byte for byte (no newline translation). std::nullopt, with
/// errno telling why, when it cannot be opened or read: for files that may legitimately be absent.
std::optional<std::string> TryReadTextFile(const std::string& path);

/// The whole content of file `path`, byte for byte. Throws wcs::InputError
/// "PATH: cannot open: REASON", or with `what` (e.g. "the policy file")
/// "PATH: cannot open WHAT: REASON", REASON the system's text for errno.
std::string ReadTextFile(const std::string& path, const std::string& what = "");

/// Creates directory `dir` (and parents) if missing. Throws wcs::InputError if it exists as a
/// file or cannot be created.
void EnsureDirectory(const std::string& dir);

/// Checks, before any work, that `dir` can be used for output: it is a directory or does not
/// exist yet. Creates nothing. Throws wcs::InputError.
void CheckOutputDirectory(const std::string& dir);

/// CheckOutputDirectory(dir), and unless `force`, refuses a directory that already holds one of
/// `files` (results of an earlier run), naming it and --force. Throws wcs::InputError.
void CheckOutputDirectory(const std::string& dir, const std::vector<std::string>& files, bool force);

/// Formats a double so that it reads back exactly (shortest round-trip form, "inf"/"nan" kept).
std::string FormatDouble(double v);

}  // namespace wcs::formats

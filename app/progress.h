#pragma once
// Progress of long commands on a terminal (docs/reliability.md, "Progress"): one line on stderr,
// redrawn in place, with done/total, the elapsed time and an estimate of the time left; nothing at
// all when stderr is not a terminal (logs, pipes, tests) or with --quiet.

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace wcs::app {

/// "M:SS" under an hour, "H:MM:SS" from an hour on; "--:--" for a negative or non-finite value.
std::string FormatDuration(double seconds);

/// The progress line, e.g. "train [########............] 120/300  40%  elapsed 0:12  ETA 0:18  cost 1.2e+04":
/// `label`, a bar of `bar` characters, done/total, the percentage, the elapsed time and the time
/// left, estimated as elapsed (total - done) / (done - done_at_start) ("--:--" before the first
/// item of this run is done; done_at_start: the items done when the clock started, e.g. by an
/// interrupted run), then `extra` when not empty. `total` <= 0 gives "LABEL DONE  elapsed T  EXTRA"
/// (no bar, no ETA).
std::string FormatProgress(const std::string& label, long long done, long long total, double elapsed_seconds,
                           const std::string& extra = "", int bar = 24, long long done_at_start = 0);

/// Whether a command shows progress: not `quiet` and file descriptor `fd` (stderr) is a terminal.
bool ShowProgress(bool quiet, int fd = 2);

/// A progress line on `out` (stderr): "\r" + FormatProgress + "\x1b[K" (clear to the end of the
/// line), redrawn at most every 0.1 s and always when done reaches total; Message() prints a
/// line above it; Finish() (and the destructor) ends it with a newline. When not `enabled` every
/// call does nothing. Safe to call from several threads.
class ProgressLine {
 public:
  ProgressLine(std::string label, long long total, bool enabled, std::FILE* out = stderr);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  bool enabled() const { return enabled_; }
  long long total() const { return total_; }
  /// `done` of total items are finished; `extra` is shown after the times.
  void Update(long long done, const std::string& extra = "");
  /// Nothing is drawn before `seconds` have passed since the clock started (a short run stays
  /// silent); 0 by default.
  void SetDelay(double seconds) { delay_ = seconds; }
  /// The total, when known only once work has started (the clock keeps running).
  void SetTotal(long long total);
  /// One more item finished.
  void Increment(const std::string& extra = "");
  /// A new phase: a new label and total, the clock restarted with `done_at_start` items done (the
  /// current line is ended first).
  void Restart(std::string label, long long total, long long done_at_start = 0);
  /// `line` on a line of its own above the progress line.
  void Message(const std::string& line);
  /// Ends the progress line with a newline (when anything was drawn).
  void Finish();

 private:
  void Draw(bool force);

  std::string label_;
  long long total_ = 0, done_ = 0, done_at_start_ = 0;
  bool enabled_ = false, drawn_ = false;
  std::FILE* out_;
  std::string extra_;
  double delay_ = 0.0;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

}  // namespace wcs::app

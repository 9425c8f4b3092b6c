#include "app/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace wcs::app {

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long long s = static_cast<long long>(std::llround(seconds));
  char buf[48];
  if (s < 3600) std::snprintf(buf, sizeof buf, "%lld:%02lld", s / 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

std::string FormatProgress(const std::string& label, long long done, long long total, double elapsed, const std::string& extra,
                           int bar, long long done_at_start) {
  std::string out = label;
  char buf[96];
  if (total > 0) {
    const long long d = std::min(std::max(done, 0LL), total);
    const int fill = static_cast<int>(static_cast<double>(bar) * d / total);
    out += " [" + std::string(fill, '#') + std::string(bar - fill, '.') + "]";
    std::snprintf(buf, sizeof buf, " %lld/%lld %3d%%", d, total, static_cast<int>(100.0 * d / total));
    out += buf;
    out += "  elapsed " + FormatDuration(elapsed);
    const long long here = d - std::max(0LL, done_at_start);
    out += "  ETA " +
           (here > 0 ? FormatDuration(elapsed * static_cast<double>(total - d) / static_cast<double>(here)) : std::string("--:--"));
  } else {
    std::snprintf(buf, sizeof buf, " %lld", done);
    out += buf;
    out += "  elapsed " + FormatDuration(elapsed);
  }
  if (!extra.empty()) out += "  " + extra;
  return out;
}

bool ShowProgress(bool quiet, int fd) { return !quiet && ::isatty(fd) == 1; }

ProgressLine::ProgressLine(std::string label, long long total, bool enabled, std::FILE* out)
    : label_(std::move(label)), total_(total), enabled_(enabled), out_(out), start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressLine::~ProgressLine() { Finish(); }

void ProgressLine::Draw(bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (!force && drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (!drawn_ && elapsed < delay_) return;
  last_draw_ = now;
  std::fprintf(out_, "\r%s\x1b[K", FormatProgress(label_, done_, total_, elapsed, extra_, 24, done_at_start_).c_str());
  std::fflush(out_);
  drawn_ = true;
}

void ProgressLine::Update(long long done, const std::string& extra) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = done;
  extra_ = extra;
  Draw(total_ > 0 && done_ >= total_);
}

void ProgressLine::SetTotal(long long total) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  total_ = total;
}

void ProgressLine::Increment(const std::string& extra) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++done_;
  if (!extra.empty()) extra_ = extra;
  Draw(total_ > 0 && done_ >= total_);
}

void ProgressLine::Restart(std::string label, long long total, long long done_at_start) {
  if (!enabled_) return;
  Finish();
  std::lock_guard<std::mutex> lock(mutex_);
  label_ = std::move(label);
  total_ = total;
  done_ = done_at_start_ = done_at_start;
  extra_.clear();
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

void ProgressLine::Message(const std::string& line) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  std::fprintf(out_, "%s%s\n", drawn_ ? "\r\x1b[K" : "", line.c_str());
  if (drawn_) Draw(true);
  std::fflush(out_);
}

void ProgressLine::Finish() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (drawn_) {
    Draw(true);
    std::fprintf(out_, "\n");
    std::fflush(out_);
  }
  drawn_ = false;
}

}  // namespace wcs::app

// Progress on a terminal: the progress line's text, that it is redrawn in place and ended, and
// that it shows on stderr only when stderr is a terminal (a pseudo-terminal from openpty here)
// and never with --quiet or into a file or pipe, so logs and tests stay clean.

#include "app/progress.h"

#include <fcntl.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace wcs::app {
namespace {

using wcs::testing::TempDir;

TEST(FormatDuration, IsMinutesAndSecondsUnderAnHourAndHoursFromThenOn) {
  EXPECT_EQ(FormatDuration(0), "0:00");
  EXPECT_EQ(FormatDuration(59.4), "0:59");
  EXPECT_EQ(FormatDuration(61), "1:01");
  EXPECT_EQ(FormatDuration(3599), "59:59");
  EXPECT_EQ(FormatDuration(3600), "1:00:00");
  EXPECT_EQ(FormatDuration(3 * 3600 + 25 * 60 + 7), "3:25:07");
  EXPECT_EQ(FormatDuration(-1), "--:--");
  EXPECT_EQ(FormatDuration(1.0 / 0.0), "--:--");
}

TEST(FormatProgress, ShowsABarDoneOfTotalElapsedAndTheTimeLeftAtTheRateSoFar) {
  // 30 of 120 in 15 s: 0.5 s each, 90 left, so 45 s to go.
  EXPECT_EQ(FormatProgress("train", 30, 120, 15.0, "cost 12.5", 8), "train [##......] 30/120  25%  elapsed 0:15  ETA 0:45  cost 12.5");
  EXPECT_EQ(FormatProgress("train", 0, 120, 2.0, "", 4), "train [....] 0/120   0%  elapsed 0:02  ETA --:--");
  EXPECT_EQ(FormatProgress("x", 120, 120, 65.0, "", 4), "x [####] 120/120 100%  elapsed 1:05  ETA 0:00");
  EXPECT_EQ(FormatProgress("x", 200, 120, 65.0, "", 4), "x [####] 120/120 100%  elapsed 1:05  ETA 0:00") << "done is capped";
  // A resumed run: 50 done before the clock started, 10 since in 20 s: 2 s each for the 60 left.
  EXPECT_EQ(FormatProgress("train", 60, 120, 20.0, "", 4, 50), "train [##..] 60/120  50%  elapsed 0:20  ETA 2:00");
  EXPECT_EQ(FormatProgress("sweep", 7, 0, 3.0, "last run"), "sweep 7  elapsed 0:03  last run") << "total unknown";
}

std::string ReadAll(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s += static_cast<char>(c);
  return s;
}

TEST(ProgressLine, RedrawsOneLineInPlaceAndEndsItWithANewline) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine line("work", 3, /*enabled=*/true, f);
    line.Update(1);
    line.Message("a message");
    line.Update(3, "done");  // the last item: always drawn
  }
  const std::string s = ReadAll(f);
  std::fclose(f);
  EXPECT_EQ(s.rfind("\rwork [", 0), 0u) << s;
  EXPECT_NE(s.find("\r\x1b[Ka message\n"), std::string::npos) << "the message replaces the line, which is drawn again below";
  EXPECT_NE(s.find("3/3 100%"), std::string::npos) << s;
  EXPECT_NE(s.find("done\x1b[K"), std::string::npos) << s;
  EXPECT_EQ(s.back(), '\n');
  int newlines = 0;
  for (char c : s) newlines += c == '\n';
  EXPECT_EQ(newlines, 2) << "the message's and the end's";
}

TEST(ProgressLine, DisabledWritesNothingAndADelayKeepsAShortRunSilent) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine off("work", 3, /*enabled=*/false, f);
    off.Update(1);
    off.Message("nothing");
    off.Update(3);
    ProgressLine quick("work", 3, /*enabled=*/true, f);
    quick.SetDelay(60.0);
    quick.Update(1);
    quick.Update(3);
  }
  EXPECT_EQ(ReadAll(f), "");
  std::fclose(f);
}

TEST(ShowProgress, IsTrueOnATerminalOnlyAndNeverWhenQuiet) {
  int master = -1, slave = -1;
  ASSERT_EQ(::openpty(&master, &slave, nullptr, nullptr, nullptr), 0) << std::strerror(errno);
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  EXPECT_TRUE(ShowProgress(false, slave));
  EXPECT_FALSE(ShowProgress(true, slave));
  EXPECT_FALSE(ShowProgress(false, pipe_fds[1]));
  for (int fd : {master, slave, pipe_fds[0], pipe_fds[1]}) ::close(fd);
}

// A short training: a scenario of paper-noisy without pre-training.
std::string QuickScenario(const TempDir& tmp) {
  std::string text = wcs::testing::ReadFile(wcs::testing::SourcePath("scenarios/paper-noisy.yaml"));
  if (const auto at = text.find("\nlearner:"); at != std::string::npos) text.resize(at + 1);
  const std::string path = tmp / "quick.yaml";
  std::ofstream(path) << text << "learner:\n  pretrain_iterations: 0\n";
  return path;
}

// Runs wcs with `args`, its stderr a pseudo-terminal (stdout to /dev/null); what it wrote there.
std::string StderrOnATerminal(const std::vector<std::string>& args, int* status) {
  int master = -1, slave = -1;
  if (::openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) return "openpty failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(slave, 2);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::close(master);
    std::vector<char*> argv;
    std::string bin = WCS_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    std::_Exit(127);
  }
  ::close(slave);
  std::string out;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n > 0) out.append(buf, static_cast<std::size_t>(n));
    else if (n < 0 && errno == EINTR) continue;
    else break;  // EIO once the child closed the terminal
  }
  ::close(master);
  ::waitpid(pid, status, 0);
  return out;
}

TEST(TrainProgress, IsDrawnOnATerminalAndNotIntoAFileOrWithQuiet) {
  TempDir tmp;
  const std::string scenario = QuickScenario(tmp);
  int status = -1;
  const std::string tty = StderrOnATerminal(
      {"train", scenario, "--iterations", "6", "--episodes", "8", "--horizon", "4", "--out", tmp / "a"}, &status);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << tty;
  EXPECT_NE(tty.find("\rtrain ["), std::string::npos) << tty;
  EXPECT_NE(tty.find("6/6 100%"), std::string::npos) << tty;
  EXPECT_NE(tty.find("ETA"), std::string::npos) << tty;

  const std::string quiet = StderrOnATerminal(
      {"train", scenario, "--iterations", "6", "--episodes", "8", "--horizon", "4", "--quiet", "--out", tmp / "b"}, &status);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << quiet;
  EXPECT_EQ(quiet, "");

  const wcs::testing::CommandResult file =
      wcs::testing::RunWcs("train '" + scenario + "' --iterations 6 --episodes 8 --horizon 4 --out '" + (tmp / "c") + "'");
  ASSERT_EQ(file.exit_code, 0) << file.err;
  EXPECT_EQ(file.err, "") << "no progress into a file";
}

}  // namespace
}  // namespace wcs::app

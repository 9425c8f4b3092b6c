// Whole outputs under a full disk, locks of every command that writes a folder, and the memory
// check under a lowered address-space limit (issue 15; docs/reliability.md).
//
// Disk full: each command runs with its output on a small tmpfs (mounted in a user and mount
// namespace, `unshare -rm`; skipped with a message where that is not allowed) that the test fills
// up, once with no byte free and once with 4 KiB free, over an earlier result put there first
// (--force). Each must exit 1 with one line naming the file it could not write ("No space left
// on device"), leave no staging folder, and leave the earlier result byte for byte. The same
// with RLIMIT_FSIZE (SIGXFSZ ignored, so a write past the limit fails with EFBIG), which needs
// no mount.

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

#if defined(__SANITIZE_ADDRESS__)
#define WCS_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define WCS_TEST_ASAN 1
#endif
#endif

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::vector<std::string> LinesOf(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Every regular file under `dir`, by relative path, with its bytes.
std::map<std::string, std::string> Tree(const std::string& dir) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = ReadFile(e.path().string());
  return files;
}

// Names under `dir` (recursively) of staging folders and temporary files wcs writes through.
std::vector<std::string> Leftovers(const std::string& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return found;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp-") != std::string::npos || name.find(".tmp.") != std::string::npos || name.find(".resume") != std::string::npos)
      found.push_back(e.path().string());
  }
  return found;
}

// paper-noisy with 20 pre-training iterations, written into `tmp`.
std::string QuickScenario(const TempDir& tmp) {
  std::string text = ReadFile(SourcePath("scenarios/paper-noisy.yaml"));
  if (const auto at = text.find("\nlearner:"); at != std::string::npos) text.resize(at + 1);
  const std::string path = tmp / "quick.yaml";
  std::ofstream(path) << text << "learner:\n  pretrain_iterations: 20\n";
  return path;
}

std::string SmallSweep(const TempDir& tmp) {
  const std::string sweep = tmp / "sweep.yaml";
  std::ofstream(sweep) << "base: " << SourcePath("scenarios/paper-noisy.yaml") << "\nrun: baselines\npolicies: [equal, control-aware]\n"
                       << "grid:\n  power_budget: [2, 3]\nset:\n  test.episodes: 200\n  test.horizon: 6\n";
  return sweep;
}

// One command of the disk-full tests: ARGS with {OUT} the output folder; EARLIER the same
// command's earlier result (written into {OUT} first, on a disk with room).
struct Command {
  std::string name, args, earlier;
};

std::vector<Command> Commands(const TempDir& tmp) {
  const std::string noisy = Quote(SourcePath("scenarios/paper-noisy.yaml"));
  const std::string pendulum = Quote(SourcePath("scenarios/pendulum-nonlinear.yaml"));
  const std::string quick = Quote(QuickScenario(tmp)), sweep = Quote(SmallSweep(tmp));
  return {
      {"simulate", "simulate " + noisy + " --policy equal,control-aware --episodes 400 --horizon 30 --seed 2 --no-figures --force --out {OUT}",
       "simulate " + noisy + " --episodes 20 --horizon 5 --no-figures --out {OUT}"},
      {"evaluate", "evaluate " + noisy + " --episodes 400 --horizon 30 --seed 2 --no-figures --force --out {OUT}",
       "evaluate " + noisy + " --episodes 20 --horizon 5 --no-figures --out {OUT}"},
      {"train", "train " + quick + " --iterations 2 --episodes 20 --horizon 5 --seed 9 --quiet --force --out {OUT}",
       "train " + quick + " --iterations 2 --episodes 20 --horizon 5 --seed 5 --quiet --out {OUT}"},
      {"linearisation-study",
       "linearisation-study " + pendulum +
           " --amplitudes 0.05,0.1,0.2,0.3,0.4,0.5,0.6,0.7 --noise-scale 0,0.5,1,2 --episodes 30 --horizon 10 --seed 2 --quiet --force --out {OUT}",
       "linearisation-study " + pendulum + " --amplitudes 0.1 --episodes 5 --horizon 5 --quiet --out {OUT}"},
      // The earlier result is half of the sweep (shard 0/2); the run does the other half.
      {"sweep", "sweep " + sweep + " --force --quiet --no-figures --out {OUT}",
       "sweep " + sweep + " --shard 0/2 --quiet --no-figures --out {OUT}"},
  };
}

std::string With(std::string args, const std::string& out) {
  const std::string key = "{OUT}";
  for (std::size_t at = args.find(key); at != std::string::npos; at = args.find(key, at)) args.replace(at, key.size(), Quote(out));
  return args;
}

std::string Shell(const std::string& script) { return "sh -c " + Quote(script); }

bool TmpfsAllowed(const TempDir& tmp) {
  fs::create_directory(tmp / "probe");
  return std::system(("unshare -rm " + Shell("mount -t tmpfs -o size=64k tmpfs " + Quote(tmp / "probe")) + " >/dev/null 2>&1").c_str()) == 0;
}

// What a failing run must leave: status 1, one line naming a file under `where` and `reason`,
// no staging folder, the earlier result byte for byte.
void ExpectCleanFailure(const std::string& name, int status, const std::string& err, const std::string& where,
                        const std::string& reason, const std::map<std::string, std::string>& before,
                        const std::map<std::string, std::string>& after, const std::vector<std::string>& leftovers) {
  SCOPED_TRACE(name);
  EXPECT_EQ(status, 1) << err;
  std::vector<std::string> lines;
  for (const std::string& l : LinesOf(err))
    if (l.rfind("wcs: warning:", 0) != 0) lines.push_back(l);  // a figure gnuplot could not draw is a warning
  ASSERT_EQ(lines.size(), 1u) << err;
  EXPECT_EQ(lines[0].rfind("wcs " + name + ": failure: cannot write " + where, 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find(": " + reason), std::string::npos) << lines[0];
  EXPECT_EQ(lines[0].find(".tmp"), std::string::npos) << "the file as the user knows it, not its staging path: " << lines[0];
  EXPECT_TRUE(leftovers.empty()) << leftovers.front();
  EXPECT_EQ(after.size(), before.size());
  for (const auto& [file, bytes] : before) {
    const auto it = after.find(file);
    EXPECT_TRUE(it != after.end() && it->second == bytes) << file << " of the earlier result changed or is gone";
  }
}

TEST(DiskFull, EveryCommandFailsWithOneLineNamingTheFileAndKeepsTheEarlierResult) {
  TempDir tmp;
  if (!TmpfsAllowed(tmp)) GTEST_SKIP() << "cannot mount a tmpfs in a user namespace here (unshare -rm): disk-full cases not run";
  int checked = 0;
  for (const Command& c : Commands(tmp)) {
    // The earlier result, made on the ordinary disk and copied onto the small one.
    const std::string prepared = tmp / ("earlier-" + c.name);
    const CommandResult made = RunWcs(With(c.earlier, prepared));
    ASSERT_EQ(made.exit_code, 0) << c.name << ": " << made.err;
    const std::map<std::string, std::string> before = Tree(prepared);
    for (int free_kib : {0, 4}) {
      SCOPED_TRACE(c.name + " with " + std::to_string(free_kib) + " KiB free");
      const std::string disk = tmp / ("disk-" + c.name + "-" + std::to_string(free_kib)), seen = disk + "-after";
      fs::create_directories(disk);
      const std::string out = disk + "/out";
      // Mount, put the earlier result there, fill the disk (leaving free_kib), run, and copy what
      // is left back out before the namespace (and the tmpfs) goes.
      const std::string script =
          "mount -t tmpfs -o size=2m tmpfs " + Quote(disk) + " && cp -a " + Quote(prepared) + " " + Quote(out) +
          " && (dd if=/dev/zero of=" + Quote(disk + "/filler") + " bs=4k >/dev/null 2>&1; true)" +
          (free_kib ? " && truncate -s -" + std::to_string(free_kib) + "K " + Quote(disk + "/filler") : std::string()) +
          // LeakSanitizer's stop-the-world may not work in a user namespace; the same failures are
          // leak-checked by the RLIMIT_FSIZE test, which needs none.
          " && (ASAN_OPTIONS=\"${ASAN_OPTIONS:-}:detect_leaks=0\" " + WCS_BINARY + " " + With(c.args, out) + " >/dev/null 2>" + Quote(tmp / "err") + "; echo $? >" + Quote(tmp / "status") +
          ") && rm -f " + Quote(disk + "/filler") + " && mkdir " + Quote(seen) + " && cp -a " + Quote(disk) + "/. " + Quote(seen);
      ASSERT_EQ(std::system(("unshare -rm " + Shell(script)).c_str()), 0) << script;
      ExpectCleanFailure(c.name, std::atoi(ReadFile(tmp / "status").c_str()), ReadFile(tmp / "err"), disk + "/",
                         "No space left on device", before, Tree(seen + "/out"), Leftovers(seen));
      ++checked;
    }
  }
  std::printf("[ measure  ] %d disk-full cases\n", checked);
}

// Runs `command` through sh with RLIMIT_FSIZE = `bytes` and SIGXFSZ ignored (a write past the
// limit then fails with EFBIG instead of killing the process); returns the exit status.
int RunWithFileSizeLimit(const std::string& command, rlim_t bytes, const std::string& err_file) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const struct rlimit rl = {bytes, bytes};
    ::setrlimit(RLIMIT_FSIZE, &rl);
    const std::string cmd = command + " >/dev/null 2>" + Quote(err_file);
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(DiskFull, AFileSizeLimitFailsEveryCommandTheSameWayWithoutAMount) {
  TempDir tmp;
  int checked = 0;
  for (const Command& c : Commands(tmp)) {
    const std::string out = tmp / ("out-" + c.name);
    ASSERT_EQ(RunWcs(With(c.earlier, out)).exit_code, 0) << c.name;
    const std::map<std::string, std::string> before = Tree(out);
    // 4 KiB: the small files of a result fit, its tables or the policy do not.
    const int status = RunWithFileSizeLimit(std::string(WCS_BINARY) + " " + With(c.args, out), 4096, tmp / "err");
    ExpectCleanFailure(c.name, status, ReadFile(tmp / "err"), tmp.path() + "/", "File too large", before, Tree(out),
                       Leftovers(tmp.path()));
    ++checked;
  }
  std::printf("[ measure  ] %d file-size-limit cases\n", checked);
}

// A first result into a new folder that then fails leaves no folder at all.
TEST(DiskFull, AFailedFirstRunLeavesNoOutputFolder) {
  TempDir tmp;
  for (const Command& c : Commands(tmp)) {
    SCOPED_TRACE(c.name);
    const std::string out = tmp / ("new-" + c.name);
    const int status = RunWithFileSizeLimit(std::string(WCS_BINARY) + " " + With(c.args, out), 4096, tmp / "err");
    EXPECT_EQ(status, 1) << ReadFile(tmp / "err");
    EXPECT_NE(ReadFile(tmp / "err").find("File too large"), std::string::npos) << ReadFile(tmp / "err");
    if (c.name == "sweep") {
      // A sweep keeps the runs it finished (it resumes): every run folder there is whole.
      for (const auto& entry : Tree(out)) {
        const std::string& file = entry.first;
        if (file.find("runs/") == 0 && file.size() > 4 && file.substr(file.size() - 4) == "done") {
          EXPECT_TRUE(fs::exists(out + "/" + fs::path(file).parent_path().string() + "/row.csv")) << file;
        }
      }
    } else {
      EXPECT_FALSE(fs::exists(out)) << "partial output folder left behind";
    }
    EXPECT_TRUE(Leftovers(tmp.path()).empty()) << Leftovers(tmp.path()).front();
  }
}

// --- Locks ------------------------------------------------------------------------------------

// Runs `command` (sh) while flock(1) holds `lock` in `mode` (-x or -s): the holder is started in
// the background, waited for until the lock is taken, and ended after the command; returns the
// command's exit status. (flock -o: the holder itself keeps the lock, not its `sleep`.)
int HoldingLock(const std::string& lock, const std::string& mode, const std::string& command) {
  const std::string script = "flock -o " + mode + " " + Quote(lock) + " sleep 30 </dev/null >/dev/null 2>&1 & h=$!; until ! flock -n -x " +
                             Quote(lock) + " true; do sleep 0.02; done; " + command +
                             "; s=$?; pkill -P $h; kill $h 2>/dev/null; wait $h 2>/dev/null; exit $s";
  const int status = std::system(Shell(script).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Locks, LinearisationStudyAndSweepsRefuseASecondRunIntoTheSameFolder) {
  TempDir tmp;
  const std::string pendulum = Quote(SourcePath("scenarios/pendulum-nonlinear.yaml")), sweep = Quote(SmallSweep(tmp));
  const std::string out = tmp / "o", lock = tmp / ".o.lock";
  struct Case {
    std::string mode, args, expected;
  };
  const std::string held = "--out: '" + out + "' is in use by another wcs";
  const Case cases[] = {
      {"-x", "linearisation-study " + pendulum + " --amplitudes 0.1 --episodes 5 --horizon 5 --quiet --out " + Quote(out), held + " run (it holds the lock " + lock + ")"},
      {"-x", "sweep " + sweep + " --quiet --no-figures --out " + Quote(out), held + " sweep run (it holds the lock " + lock + ")"},
      {"-s", "sweep " + sweep + " --quiet --no-figures --out " + Quote(out), held + " sweep run (it holds the lock " + lock + ")"},
      {"-x", "sweep " + sweep + " --shard 0/2 --quiet --no-figures --out " + Quote(out), held + " sweep run (it holds the lock " + lock + ")"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const int status = HoldingLock(lock, c.mode, "'" + std::string(WCS_BINARY) + "' " + c.args + " 2>" + Quote(tmp / "err") + " >/dev/null");
    const std::string err = ReadFile(tmp / "err");
    EXPECT_EQ(status, 2) << err;
    EXPECT_EQ(LinesOf(err).size(), 1u) << err;
    EXPECT_NE(err.find(c.expected), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(out)) << "nothing written";
  }
  // Shards of one sweep run side by side (the folder lock shared), the same shard twice does not.
  const std::string shard_lock = tmp / ".o.shard-1-of-2.lock";
  // While shard 1/2's lock is held: shard 1/2 is refused, shard 0/2 runs.
  const std::string wcs = "'" + std::string(WCS_BINARY) + "' sweep " + sweep + " --quiet --no-figures --out " + Quote(out);
  HoldingLock(shard_lock, "-x", wcs + " --shard 1/2 2>" + Quote(tmp / "err") + " >/dev/null; a=$?; " + wcs + " --shard 0/2 2>" +
                                    Quote(tmp / "err0") + " >/dev/null; echo $a $? >" + Quote(tmp / "status"));
  EXPECT_EQ(ReadFile(tmp / "status"), "2 0\n") << ReadFile(tmp / "err") << ReadFile(tmp / "err0");
  EXPECT_NE(ReadFile(tmp / "err").find("in use by another wcs sweep run of shard 1/2 (it holds the lock " + shard_lock + ")"),
            std::string::npos) << ReadFile(tmp / "err");
  const CommandResult rest = RunWcs("sweep " + sweep + " --shard 1/2 --quiet --no-figures --out " + Quote(out));
  EXPECT_EQ(rest.exit_code, 0) << rest.err;
  EXPECT_NE(RunWcs("sweep --status " + Quote(out)).out.find("done 2, failed 0, pending 0"), std::string::npos);
}

// A done run whose results were removed or emptied afterwards is pending for --status and is
// redone, like one whose row.csv was damaged.
TEST(WholeOutputs, ASweepRunMissingItsResultsIsPendingAndRedone) {
  TempDir tmp;
  const std::string sweep = Quote(SmallSweep(tmp)), out = tmp / "o";
  ASSERT_EQ(RunWcs("sweep " + sweep + " --quiet --no-figures --out " + Quote(out)).exit_code, 0);
  std::vector<std::string> runs;
  for (const auto& e : fs::recursive_directory_iterator(out + "/runs"))
    if (e.path().filename() == "done") runs.push_back(e.path().parent_path().string());
  ASSERT_EQ(runs.size(), 2u);
  const std::string eval = ReadFile(runs[0] + "/eval.csv"), json = ReadFile(runs[1] + "/evaluation.json");
  fs::remove(runs[0] + "/eval.csv");
  std::ofstream(runs[1] + "/evaluation.json", std::ios::trunc).flush();  // empty
  EXPECT_NE(RunWcs("sweep --status " + Quote(out)).out.find("done 0, failed 0, pending 2"), std::string::npos);
  ASSERT_EQ(RunWcs("sweep " + sweep + " --quiet --no-figures --out " + Quote(out)).exit_code, 0);
  EXPECT_EQ(ReadFile(runs[0] + "/eval.csv"), eval) << "redone to the same bytes";
  EXPECT_EQ(ReadFile(runs[1] + "/evaluation.json"), json);
  EXPECT_NE(RunWcs("sweep --status " + Quote(out)).out.find("done 2, failed 0, pending 0"), std::string::npos);
}

// --- Train: the state of a run beside --out, the result in one step ---------------------------

TEST(WholeOutputs, TrainWritesItsStateBesideTheOutputAndTheResultInOneStep) {
  TempDir tmp;
  const std::string quick = Quote(QuickScenario(tmp)), out = tmp / "t";
  const std::string flags = " --iterations 100 --episodes 50 --horizon 10 --quiet";
  ASSERT_EQ(RunWcs("train " + quick + flags + " --seed 5 --out " + Quote(out)).exit_code, 0);
  std::ofstream(out + "/notes.txt") << "mine\n";
  const std::map<std::string, std::string> first = Tree(out);
  EXPECT_EQ(first.count("checkpoint.json"), 0u);
  EXPECT_FALSE(fs::exists(tmp / ".t.resume")) << "a finished run keeps no state";
  // SIGTERM right after the first checkpoint (every iteration): --out is still the earlier
  // result, the state is in PARENT/.NAME.resume, and --resume finishes the run.
  const std::string cmd = "'" + std::string(WCS_BINARY) + "' train " + quick + flags + " --seed 6 --checkpoint-every 1 --force --out " +
                          Quote(out) + " 2>/dev/null & pid=$!; while [ ! -f " + Quote(tmp / ".t.resume/checkpoint.json") +
                          " ] && kill -0 $pid 2>/dev/null; do sleep 0.01; done; kill -TERM $pid; wait $pid; echo $? > " +
                          Quote(tmp / "status");
  std::system(cmd.c_str());
  const int status = std::atoi(ReadFile(tmp / "status").c_str());
  if (status == 0) GTEST_SKIP() << "the training finished before it could be stopped";
  EXPECT_EQ(status, 128 + SIGTERM);
  EXPECT_TRUE(Tree(out) == first) << "--out changed while the new run was going";
  EXPECT_TRUE(fs::exists(tmp / ".t.resume/checkpoint.json"));
  const CommandResult resumed = RunWcs("train --resume " + Quote(out) + " --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_FALSE(fs::exists(tmp / ".t.resume"));
  EXPECT_NE(ReadFile(out + "/policy.json"), first.at("policy.json"));
  EXPECT_EQ(ReadFile(out + "/notes.txt"), "mine\n") << "files of the folder that train does not write are kept";
  ASSERT_EQ(RunWcs("train " + quick + flags + " --seed 6 --out " + Quote(tmp / "u")).exit_code, 0);
  EXPECT_EQ(ReadFile(out + "/policy.json"), ReadFile(tmp / "u/policy.json")) << "the resumed run is the uninterrupted one";
}

// --- Memory: the address-space limit is a limit too ------------------------------------------

// Runs wcs `args` with RLIMIT_AS = `bytes`; returns the status, stderr in `err`.
int RunWithAddressSpaceLimit(const std::string& args, rlim_t bytes, std::string* err, const std::string& err_file) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const struct rlimit rl = {bytes, bytes};
    ::setrlimit(RLIMIT_AS, &rl);
    const std::string cmd = "exec '" + std::string(WCS_BINARY) + "' " + args + " >/dev/null 2>" + Quote(err_file);
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  *err = ReadFile(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(MemoryCheck, ALoweredAddressSpaceLimitRefusesARunThatWouldNotFitBeforeAllocating) {
#ifdef WCS_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: it cannot run under RLIMIT_AS";
#endif
  TempDir tmp;
  const std::string noisy = Quote(SourcePath("scenarios/paper-noisy.yaml"));
  const rlim_t limit = rlim_t{1} << 30;  // 1 GiB: the estimates below are 4.75 GiB and 1.3 GiB
  struct Case {
    std::string args, expected;
  };
  const Case cases[] = {
      // 3 policies x 10^8 episodes x 17 bytes = 5.1e9 bytes (the environments add 1 MB).
      {"simulate " + noisy + " --policy equal,control-aware,myopic-optimal --episodes 100000000 --horizon 5",
       "wcs simulate: error: the simulation needs about 4.75 GiB of memory (3 policies x 100000000 episodes), more than 80% of the 1 GiB "
       "this process may use (its address-space limit RLIMIT_AS, ulimit -v); lower test.episodes (--episodes)"},
      {"evaluate " + noisy + " --episodes 100000000 --horizon 5", "the simulation needs about"},
      // 2000 episodes x 500 steps x the stored values of the tuned network.
      {"train " + noisy + " --episodes 2000 --horizon 500 --iterations 1 --quiet --out " + Quote(tmp / "t"),
       "wcs train: error: training needs about"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    std::string err;
    const int status = RunWithAddressSpaceLimit(c.args, limit, &err, tmp / "err");
    EXPECT_EQ(status, 2) << err;
    EXPECT_EQ(LinesOf(err).size(), 1u) << err;
    EXPECT_NE(err.find(c.expected), std::string::npos) << err;
    EXPECT_NE(err.find("this process may use (its address-space limit RLIMIT_AS, ulimit -v)"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(tmp / "t")) << "refused before anything was written";
  }
}

}  // namespace
}  // namespace wcs::testing

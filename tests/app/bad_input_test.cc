// Bad input, round two (issue 15; docs/reliability.md): every case exits with status 2 (or 1 for
// a numerical failure), prints one line of bounded length naming the file or the --set, the key
// and what was expected, and leaves no output behind. The corpus is tests/data/bad/round2
// (cases.txt: a command line and the text the message must hold); special files (FIFOs,
// devices, directories, oversize files) and damaged checkpoints are made here.

#include <signal.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The longest message the CLI prints (app/cli.cc cuts at 1000 characters and says so).
constexpr std::size_t kMaxLine = 1100;

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

void Replace(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
}

std::string Quote(const std::string& s) { return "'" + s + "'"; }


struct Case {
  std::string args, expected;
  int status = 2;
};

// Checks one case: exit status, one line, bounded, containing `expected`, nothing at `out`.
void Check(const Case& c, const std::string& out) {
  SCOPED_TRACE(c.args.substr(0, 300));
  const CommandResult r = RunWcs(c.args);
  EXPECT_EQ(r.exit_code, c.status) << r.err.substr(0, 2000);
  EXPECT_EQ(Lines(r.err), 1) << r.err.substr(0, 2000);
  EXPECT_LE(r.err.size(), kMaxLine) << "a message of bounded length";
  EXPECT_NE(r.err.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << r.err.substr(0, 2000);
  EXPECT_FALSE(fs::exists(out)) << "output left behind in " << out;
}

TEST(BadInputRoundTwo, EveryCaseOfTheCorpusExitsTwoWithOneBoundedLineAndLeavesNoOutput) {
  const std::string dir = TestDataPath("bad/round2");
  std::istringstream manifest(ReadFile(dir + "/cases.txt"));
  int checked = 0;
  for (std::string line; std::getline(manifest, line);) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t bar = line.rfind(" | ");
    ASSERT_NE(bar, std::string::npos) << line;
    Case c{line.substr(0, bar), line.substr(bar + 3)};
    TempDir tmp;
    const std::string out = tmp / "out";
    for (std::string* s : {&c.args, &c.expected}) {
      Replace(*s, "{NOISY}", s == &c.args ? Quote(SourcePath("scenarios/paper-noisy.yaml")) : SourcePath("scenarios/paper-noisy.yaml"));
      Replace(*s, "{OUT}", s == &c.args ? Quote(out) : out);
      Replace(*s, "{D}", s == &c.args ? Quote(dir) : dir);
      Replace(*s, "{NL}", "\n");
    }
    Check(c, out);
    ++checked;
  }
  std::printf("[ measure  ] %d corpus cases of tests/data/bad/round2/cases.txt\n", checked);
  EXPECT_GE(checked, 75);
}

// The policy file of tests/data/bad/round2 whose weights overflow: a numerical failure (status 1)
// that names the file, the key and the cause.
TEST(BadInputRoundTwo, OverflowingPolicyWeightsNameThePolicyFileAndTheCause) {
  TempDir tmp;
  const std::string file = TestDataPath("bad/round2/p_overflowing_weights.json");
  Check({"evaluate " + Quote(SourcePath("scenarios/paper-noisy.yaml")) + " --allow-other-scenario --episodes 5 --policy-file " +
             Quote(file) + " --out " + Quote(tmp / "out"),
         file + ": params: the policy's outputs are not finite (softmax: column ",
         1},
        tmp / "out");
}

// A file given where a regular file is read: a FIFO (never opened: it would block until a
// writer came), a character device (/dev/zero, endless), a directory, and a file beyond its cap
// (sparse: its size is checked before it is read). Each reader: scenario, base:, policy file,
// sweep file, checkpoint, and the scenario.yaml that --resume loads.
TEST(BadInputRoundTwo, SpecialAndOversizeFilesAreRefusedWithoutReadingThem) {
  TempDir tmp;
  const std::string noisy = Quote(SourcePath("scenarios/paper-noisy.yaml"));
  const std::string fifo = tmp / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string dir = tmp / "a-directory";
  fs::create_directory(dir);
  auto sparse = [&](const std::string& name, std::uintmax_t bytes) {
    const std::string path = tmp / name;
    std::ofstream(path) << "# a big file\n";
    fs::resize_file(path, bytes);
    return path;
  };
  const std::string big_yaml = sparse("big.yaml", (std::uintmax_t{4} << 20) + 1);
  const std::string big_json = sparse("big.json", (std::uintmax_t{256} << 20) + 1);
  struct Special {
    std::string path, kind, name;
  };
  const std::vector<Special> yaml_files = {{fifo, "expected a regular file, got a FIFO (named pipe)", "fifo"},
                                           {"/dev/zero", "expected a regular file, got a character device", "devzero"},
                                           {dir, "expected a regular file, got a directory", "dir"},
                                           {big_yaml, "expected a file of at most 4 MiB (the cap for this kind of file), got", "big"}};
  const std::vector<Special> json_files = {{fifo, "expected a regular file, got a FIFO (named pipe)", "fifo"},
                                           {"/dev/zero", "expected a regular file, got a character device", "devzero"},
                                           {dir, "expected a regular file, got a directory", "dir"},
                                           {big_json, "expected a file of at most 256 MiB (the cap for this kind of file), got", "big"}};
  int checked = 0;
  for (const Special& f : yaml_files) {
    const std::string out = tmp / ("out-" + f.name);
    Check({"simulate " + Quote(f.path) + " --out " + Quote(out), f.path + ": " + f.kind}, out);
    const std::string base = tmp / ("base-" + f.name + ".yaml");
    std::ofstream(base) << "name: child\nbase: " << f.path << "\n";
    Check({"simulate " + Quote(base) + " --out " + Quote(out), base + ":2: base: '" + f.path + "': " + f.path + ": " + f.kind}, out);
    Check({"sweep " + Quote(f.path) + " --out " + Quote(out), f.path + ": " + f.kind}, out);
    Check({"train " + Quote(f.path) + " --quiet --out " + Quote(out), f.path + ": " + f.kind}, out);
    // --resume DIR with DIR/scenario.yaml the special file and no checkpoint.
    const std::string run = tmp / ("run-" + f.name);
    fs::create_directory(run);
    fs::create_symlink(f.path, run + "/scenario.yaml");
    Check({"train --resume " + Quote(run) + " --quiet", run + "/scenario.yaml: " + f.kind}, run + "/policy.json");
    checked += 5;
  }
  for (const Special& f : json_files) {
    const std::string out = tmp / ("out-" + f.name);
    Check({"evaluate " + noisy + " --episodes 3 --policy-file " + Quote(f.path) + " --out " + Quote(out), f.path + ": " + f.kind}, out);
    const std::string run = tmp / ("ckpt-" + f.name);
    fs::create_directory(run);
    fs::create_symlink(f.path, run + "/checkpoint.json");
    Check({"train --resume " + Quote(run) + " --quiet", run + "/checkpoint.json: " + f.kind}, run + "/policy.json");
    checked += 2;
  }
  std::printf("[ measure  ] %d special-file cases\n", checked);
}

// --- Checkpoints ------------------------------------------------------------------------------

pid_t Spawn(const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::FILE* null = std::fopen("/dev/null", "w");
    if (null) {
      ::dup2(::fileno(null), 1);
      ::dup2(::fileno(null), 2);
    }
    std::vector<char*> argv;
    std::string bin = WCS_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    std::_Exit(127);
  }
  return pid;
}

// paper-noisy with 20 pre-training iterations, written into `tmp`.
std::string QuickScenario(const TempDir& tmp) {
  std::string text = ReadFile(SourcePath("scenarios/paper-noisy.yaml"));
  if (const auto at = text.find("\nlearner:"); at != std::string::npos) text.resize(at + 1);
  const std::string path = tmp / "quick.yaml";
  std::ofstream(path) << text << "learner:\n  pretrain_iterations: 20\n";
  return path;
}

// The state of a training run into DIR while it goes (PARENT/.NAME.resume).
std::string State(const std::string& dir) {
  const fs::path p(dir);
  return (p.parent_path() / ("." + p.filename().string() + ".resume")).string();
}

const char* kTrain[] = {"--iterations", "24", "--episodes", "100", "--horizon", "20", "--seed", "5", "--quiet"};

// Damaged checkpoints: each mutation of a real one exits 2 naming checkpoint.json and the key,
// and leaves the checkpoint as it was and no policy.json.
TEST(BadInputRoundTwo, DamagedCheckpointsExitTwoNamingTheKeyAndLeaveTheRunAlone) {
  TempDir tmp;
  const std::string scen = QuickScenario(tmp), dir = tmp / "run";
  std::vector<std::string> argv = {"train", scen, "--out", dir, "--checkpoint-every", "2"};
  argv.insert(argv.end(), std::begin(kTrain), std::end(kTrain));
  const pid_t pid = Spawn(argv);
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  json good;
  while (std::chrono::steady_clock::now() < deadline) {
    good = json::parse(ReadFile(State(dir) + "/checkpoint.json"), nullptr, false);
    if (good.is_object() && good.value("next_iteration", 0) >= 2) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ASSERT_TRUE(good.is_object() && good.value("next_iteration", 0) >= 2) << "no checkpoint to damage";
  const std::string path = State(dir) + "/checkpoint.json";
  using Mutation = std::function<void(json&)>;
  const std::vector<std::pair<Mutation, std::string>> cases = {
      {[](json& j) { j["next_iteration"] = -1; }, "next_iteration: expected an integer in [0, 2147483647], got -1"},
      {[](json& j) { j["next_iteration"] = 1.5; }, "next_iteration: expected an integer in [0, 2147483647], got 1.5"},
      {[](json& j) { j["next_iteration"] = 1e12; }, "next_iteration: expected an integer in [0, 2147483647], got 1000000000000.0"},
      {[](json& j) { j["next_iteration"] = 40; }, "history: expected 40 rows (next_iteration), got"},
      {[](json& j) { j["adam"]["steps"] = -3; }, "adam.steps: expected an integer in [0, "},
      {[](json& j) { j["adam"]["steps"] = "many"; }, "adam.steps: expected an integer in [0, "},
      {[](json& j) { j["pretrain"]["iterations"] = -20; }, "pretrain.iterations: expected an integer in [0, 2147483647], got -20"},
      {[](json& j) { j["history"][0][0] = -1; }, "history[0].iteration: expected an integer in [0, 2147483647], got -1"},
      {[](json& j) { j["history"][1][6] = -5; }, "history[1].diverged: expected an integer in [0, 2147483647], got -5"},
      {[](json& j) { j["history"][0][7] = 2; }, "history[0].skipped: expected an integer in [0, 1], got 2"},
      {[](json& j) { j["history"][0].erase(8); }, "history[0]: expected 9 columns"},
      {[](json& j) { j["adam"]["m"].erase(0); }, "adam: expected 6218 moments, got 6217 and 6218"},
      {[](json& j) { j["adam"]["v"][0] = -1.0; }, "adam.v: expected second moments >= 0"},
      {[](json& j) { j["policy"]["normalisation_scale"].erase(0); }, "policy: expected as many normalisation offsets as scales, got 21 and 20"},
      {[](json& j) { j["policy"]["normalisation_scale"][3] = 0.0; }, "policy: expected finite normalisation offsets and finite scales > 0"},
      {[](json& j) {
         j["policy"]["params"].erase(0);
         j["adam"]["m"].erase(0);
         j["adam"]["v"].erase(0);
       },
       "policy.params: expected 6218 parameters, got 6217"},
      {[](json& j) {
         j["policy"]["normalisation_offset"].erase(0);
         j["policy"]["normalisation_scale"].erase(0);
       },
       "policy.normalisation: expected 21 offsets and scales, got 20 and 20"},
      {[](json& j) { j["policy"]["params"][0] = "nan"; }, "policy/adam: contains non-finite numbers"},
      {[](json& j) { j = json::array(); }, "format: missing (is this a wcs checkpoint?)"},
      {[](json& j) { j["format"] = "wcs-policy"; }, "format: expected \"wcs-checkpoint\", got \"wcs-policy\""},
  };
  int checked = 0;
  for (const auto& [mutate, expected] : cases) {
    json j = good;
    mutate(j);
    const std::string text = j.dump();
    std::ofstream(path, std::ios::trunc) << text;
    Check({"train --resume " + Quote(dir) + " --quiet", path + ": " + expected}, dir + "/policy.json");
    EXPECT_EQ(ReadFile(path), text) << "a refused resume leaves the checkpoint alone";
    ++checked;
  }
  std::printf("[ measure  ] %d damaged checkpoints\n", checked);
}

// --resume of a run killed before its first checkpoint (only scenario.yaml written) starts it
// from the beginning: the bytes of an uninterrupted run. Changed flags are refused.
TEST(BadInputRoundTwo, ResumeOfARunKilledBeforeItsFirstCheckpointStartsOverToTheSameBytes) {
  TempDir tmp;
  const std::string scen = QuickScenario(tmp);
  std::vector<std::string> args(std::begin(kTrain), std::end(kTrain));
  std::string flags;
  for (const auto& a : args) flags += " " + a;
  const CommandResult whole = RunWcs("train " + Quote(scen) + flags + " --out " + Quote(tmp / "whole"));
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const std::string dir = tmp / "killed";
  std::vector<std::string> argv = {"train", scen, "--out", dir, "--checkpoint-every", "0"};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = Spawn(argv);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && ReadFile(State(dir) + "/scenario.yaml").empty())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ASSERT_FALSE(ReadFile(State(dir) + "/scenario.yaml").empty());
  ASSERT_FALSE(fs::exists(State(dir) + "/checkpoint.json")) << "killed before its first checkpoint";
  ASSERT_FALSE(fs::exists(dir + "/policy.json"));
  const CommandResult changed = RunWcs("train --resume " + Quote(dir) + " --iterations 30 --quiet");
  EXPECT_EQ(changed.exit_code, 2) << changed.err;
  EXPECT_NE(changed.err.find("(a run stopped before its first checkpoint) was made with another scenario or other learner flags"),
            std::string::npos) << changed.err;
  const CommandResult resumed = RunWcs("train --resume " + Quote(dir) + " --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  for (const char* f : {"train.csv", "policy.json", "train-summary.json", "scenario.yaml"})
    EXPECT_TRUE(ReadFile(tmp / ("whole/" + std::string(f))) == ReadFile(dir + "/" + f)) << f << " differs from the uninterrupted run";
}

// --- Whole outputs and locks --------------------------------------------------------------------

// The staging folders and lock of `out` beside it: PARENT/.NAME.tmp-PID must be gone after a run.
int StagingFolders(const std::string& parent) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(parent)) n += e.path().filename().string().find(".tmp-") != std::string::npos;
  return n;
}

// A failing run with --force over an earlier result leaves the whole old result (byte for byte,
// other files too) and no staging folder; a successful one replaces the results and keeps the
// other files of the folder.
TEST(WholeOutputs, ForceOverAnEarlierResultThatThenFailsKeepsTheWholeOldResult) {
  TempDir tmp;
  const std::string out = tmp / "s";
  const std::string ok = "simulate " + Quote(SourcePath("scenarios/paper-noisy.yaml")) + " --episodes 20 --horizon 5 --out " + Quote(out);
  ASSERT_EQ(RunWcs(ok).exit_code, 0);
  std::ofstream(out + "/notes.txt") << "mine\n";
  std::map<std::string, std::string> before;
  for (const auto& e : fs::directory_iterator(out)) before[e.path().filename().string()] = ReadFile(e.path().string());
  // A pendulum whose integrator may take 2 steps: CVODE fails during the simulation (status 1).
  std::string text = ReadFile(SourcePath("scenarios/pendulum-nonlinear.yaml"));
  const std::string from = "integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10}";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10, max_steps: 2}");
  std::ofstream(tmp / "fails.yaml") << text;
  const CommandResult failed = RunWcs("simulate " + Quote(tmp / "fails.yaml") + " --episodes 3 --horizon 5 --force --out " + Quote(out));
  EXPECT_EQ(failed.exit_code, 1) << failed.err;
  std::map<std::string, std::string> after;
  for (const auto& e : fs::directory_iterator(out)) after[e.path().filename().string()] = ReadFile(e.path().string());
  EXPECT_TRUE(after == before) << "the failed run changed --out";
  EXPECT_EQ(StagingFolders(tmp.path()), 0) << "staging folder left behind";
  // The same with evaluate.
  const std::string ev = tmp / "e";
  ASSERT_EQ(RunWcs("evaluate " + Quote(SourcePath("scenarios/paper-noisy.yaml")) + " --episodes 10 --horizon 5 --out " + Quote(ev)).exit_code, 0);
  const std::string summary = ReadFile(ev + "/summary.json");
  EXPECT_EQ(RunWcs("evaluate " + Quote(tmp / "fails.yaml") + " --episodes 3 --horizon 5 --force --out " + Quote(ev)).exit_code, 1);
  EXPECT_EQ(ReadFile(ev + "/summary.json"), summary);
  EXPECT_EQ(StagingFolders(tmp.path()), 0);
  // A run that succeeds replaces the results and keeps notes.txt.
  ASSERT_EQ(RunWcs(ok + " --seed 7 --force").exit_code, 0);
  EXPECT_NE(ReadFile(out + "/costs.csv"), before["costs.csv"]);
  EXPECT_EQ(ReadFile(out + "/notes.txt"), "mine\n");
  EXPECT_EQ(StagingFolders(tmp.path()), 0);
}

// While one run holds --out (its lock PARENT/.NAME.lock, held here by the test), simulate,
// evaluate and train into it are refused with one line; two trains started together: one runs,
// the other is refused.
TEST(Locks, ASecondRunIntoTheSameOutIsRefusedWhileTheFirstHoldsIt) {
  TempDir tmp;
  const std::string out = tmp / "o", noisy = Quote(SourcePath("scenarios/paper-noisy.yaml"));
  const int fd = ::open((tmp / ".o.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string held = "--out: '" + out + "' is in use by another wcs run (it holds the lock " + tmp / ".o.lock" + ")";
  Check({"simulate " + noisy + " --episodes 5 --horizon 3 --out " + Quote(out), held}, out);
  Check({"evaluate " + noisy + " --episodes 5 --horizon 3 --out " + Quote(out), held}, out);
  Check({"train " + noisy + " --iterations 1 --episodes 5 --horizon 3 --quiet --out " + Quote(out), held}, out);
  ::close(fd);
  EXPECT_EQ(RunWcs("simulate " + noisy + " --episodes 5 --horizon 3 --out " + Quote(out)).exit_code, 0) << "free again";
  // Two trainings into one new folder, the second started while the first runs.
  const std::string scen = QuickScenario(tmp), both = tmp / "both";
  std::vector<std::string> argv = {"train", scen, "--out", both};
  argv.insert(argv.end(), std::begin(kTrain), std::end(kTrain));
  const pid_t first = Spawn(argv);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && ReadFile(State(both) + "/scenario.yaml").empty())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::string flags;
  for (const char* a : kTrain) flags += std::string(" ") + a;
  const CommandResult second = RunWcs("train " + Quote(scen) + flags + " --force --out " + Quote(both));
  int status = 0;
  ::waitpid(first, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_NE(second.err.find("is in use by another wcs run"), std::string::npos) << second.err;
  EXPECT_FALSE(ReadFile(both + "/policy.json").empty());
}

// A sweep run whose row.csv is damaged after it was marked done is not done for --status and is
// rerun (not silently dropped from sweep.csv).
TEST(WholeOutputs, ASweepRunWithADamagedRowIsNotCountedDoneAndIsRerun) {
  TempDir tmp;
  const std::string sweep = tmp / "s.yaml", out = tmp / "o";
  std::ofstream(sweep) << "base: " << SourcePath("scenarios/paper-noisy.yaml") << "\nrun: baselines\npolicies: [equal, control-aware]\n"
                       << "grid:\n  power_budget: [2, 3]\nset:\n  test.episodes: 4\n  test.horizon: 3\n";
  ASSERT_EQ(RunWcs("sweep " + Quote(sweep) + " --out " + Quote(out) + " --quiet --no-figures").exit_code, 0);
  std::string row;
  for (const auto& e : fs::recursive_directory_iterator(out + "/runs"))
    if (e.path().filename() == "row.csv") {
      row = e.path().string();
      break;
    }
  ASSERT_FALSE(row.empty());
  const std::string whole = ReadFile(row);
  std::ofstream(row, std::ios::trunc) << whole.substr(0, whole.size() / 2);  // truncated
  const CommandResult status = RunWcs("sweep --status " + Quote(out));
  EXPECT_NE(status.out.find("done 1, failed 0, pending 1"), std::string::npos) << status.out;
  ASSERT_EQ(RunWcs("sweep " + Quote(sweep) + " --out " + Quote(out) + " --quiet --no-figures").exit_code, 0);
  const std::string redone = ReadFile(row);  // the same row but for its timing (the last column)
  EXPECT_EQ(redone.substr(0, redone.rfind(',')), whole.substr(0, whole.rfind(','))) << "the damaged run was redone";
  std::istringstream csv(ReadFile(out + "/sweep.csv"));
  int rows = -1;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 2);
}

// WCS_SIMD_TARGET (wcs/common/simd.h): an unknown name and a target wider than this CPU runs
// are bad input of every command, exit 2 with one line naming the variable, the names expected
// and the value found.
TEST(Environment, ABadSimdTargetIsOneLineNamingTheVariableExpectedAndFound) {
  const char* old = std::getenv("WCS_SIMD_TARGET");
  const std::string saved = old != nullptr ? old : "";
  std::vector<std::pair<std::string, std::string>> cases = {
      {"sse4", "WCS_SIMD_TARGET: expected scalar, avx2 or avx512, got 'sse4'"},
      {"AVX2", "WCS_SIMD_TARGET: expected scalar, avx2 or avx512, got 'AVX2'"}};
  for (const auto& [value, expected] : cases) {
    setenv("WCS_SIMD_TARGET", value.c_str(), 1);
    const CommandResult r = RunWcs("simulate " + Quote(std::string(WCS_SOURCE_DIR) + "/scenarios/paper-noisy.yaml") +
                                   " --episodes 5 --horizon 3 --seed 1");
    EXPECT_EQ(r.exit_code, 2) << value;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  if (old != nullptr) {
    setenv("WCS_SIMD_TARGET", saved.c_str(), 1);
  } else {
    unsetenv("WCS_SIMD_TARGET");
  }
}

// Every target this CPU runs gives a summary naming it, and the same costs to the rounding the
// targets share (paper-noisy's draws and plants do not depend on the target).
TEST(Environment, EveryAvailableSimdTargetRunsAndIsNamedInTheSummary) {
  const char* old = std::getenv("WCS_SIMD_TARGET");
  const std::string saved = old != nullptr ? old : "";
  TempDir tmp;
  std::string first;
  for (const char* t : {"scalar", "avx2", "avx512"}) {
    setenv("WCS_SIMD_TARGET", t, 1);
    const std::string out = tmp / t;
    const CommandResult r = RunWcs("simulate " + Quote(std::string(WCS_SOURCE_DIR) + "/scenarios/paper-noisy.yaml") +
                                   " --episodes 50 --horizon 10 --seed 3 --json --out " + Quote(out));
    if (r.exit_code == 2 && r.err.find("expected a target this CPU runs") != std::string::npos) continue;  // wider than the CPU
    ASSERT_EQ(r.exit_code, 0) << t << ": " << r.err;
    const json summary = json::parse(ReadFile(out + "/summary.json"));
    EXPECT_EQ(summary["simd_target"], t);
    if (first.empty()) first = r.out;
    EXPECT_EQ(r.out, first) << t << " changed the costs";
  }
  if (old != nullptr) {
    setenv("WCS_SIMD_TARGET", saved.c_str(), 1);
  } else {
    unsetenv("WCS_SIMD_TARGET");
  }
}

}  // namespace
}  // namespace wcs::testing

// Interrupted and failing runs as a user meets them: training killed with SIGKILL at a random
// iteration and resumed gives the bytes of an uninterrupted run; SIGTERM checkpoints and exits
// with 128 + 15; a resume with another scenario or other flags is refused; an existing run is not
// overwritten without --force; plants driven to overflow are counted as diverged (against the
// closed form of the open loop); CVODE failures name plant, episode, time and flag.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

// A training run small enough for a test, slow enough (tens of ms per iteration) to be killed
// in the middle.
const std::string kTrainArgs = " --iterations 24 --episodes 100 --horizon 20 --seed 5 --quiet";

std::string Noisy() { return "'" + SourcePath("scenarios/paper-noisy.yaml") + "'"; }

// paper-noisy with 20 pre-training iterations instead of the tuned 2000, written into `tmp`.
std::string QuickScenario(const TempDir& tmp) {
  std::string text = ReadFile(SourcePath("scenarios/paper-noisy.yaml"));
  if (const auto at = text.find("\nlearner:"); at != std::string::npos) text.resize(at + 1);
  const std::string path = tmp / "quick.yaml";
  WriteText(path, text + "learner:\n  pretrain_iterations: 20\n");
  return path;
}

// Starts wcs with `args` (split on spaces; no quoting needed here) and stderr into `err_file`.
pid_t Spawn(const std::vector<std::string>& args, const std::string& err_file) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::FILE* err = std::fopen(err_file.c_str(), "w");
    if (err) ::dup2(::fileno(err), 2);
    std::FILE* null = std::fopen("/dev/null", "w");
    if (null) ::dup2(::fileno(null), 1);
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

std::vector<std::string> TrainArgv(const std::string& scenario, const std::string& out, const std::string& extra) {
  std::vector<std::string> v = {"train", scenario, "--out", out};
  std::istringstream in(kTrainArgs + " " + extra);
  for (std::string w; in >> w;) v.push_back(w);
  return v;
}

// The state of a training run into DIR while it goes: PARENT/.NAME.resume (checkpoint.json,
// scenario.yaml, train.csv so far); DIR itself is written at the end, in one step.
std::string State(const std::string& dir) {
  const fs::path p(dir);
  return (p.parent_path() / ("." + p.filename().string() + ".resume")).string();
}

// next_iteration of the run's checkpoint.json, or -1 if there is none yet (it is replaced
// atomically, so a read sees a whole file).
int CheckpointIteration(const std::string& dir) {
  const std::string text = ReadFile(State(dir) + "/checkpoint.json");
  if (text.empty()) return -1;
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.contains("next_iteration") ? j["next_iteration"].get<int>() : -1;
}

// Waits until the child has written a checkpoint at or beyond `iteration`; false if it ended first.
bool WaitForCheckpoint(pid_t pid, const std::string& dir, int iteration) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline) {
    if (CheckpointIteration(dir) >= iteration) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

void ExpectSameRun(const std::string& a, const std::string& b) {
  for (const char* f : {"train.csv", "policy.json", "train-summary.json", "scenario.yaml"}) {
    const std::string x = ReadFile(a + "/" + f);
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_TRUE(x == ReadFile(b + "/" + f)) << f << " differs from the uninterrupted run";
  }
  EXPECT_FALSE(fs::exists(b + "/checkpoint.json")) << "a finished run keeps no checkpoint";
  EXPECT_FALSE(fs::exists(State(b))) << "a finished run keeps no state";
}

TEST(TrainResume, KilledWithSigkillAtARandomIterationResumesToTheBytesOfAnUninterruptedRun) {
  TempDir tmp;
  const std::string scen = QuickScenario(tmp), quick = "'" + scen + "'";
  const CommandResult whole = RunWcs("train " + quick + kTrainArgs + " --out '" + tmp / "whole" + "'");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  // The kill point: WCS_TEST_KILL_AT if set (to replay a failure), else random; printed.
  int kill_at = 0;
  if (const char* env = std::getenv("WCS_TEST_KILL_AT")) kill_at = std::atoi(env);
  else kill_at = 1 + static_cast<int>(std::random_device{}() % 20);
  std::printf("[ measure  ] SIGKILL once the checkpoint of iteration %d exists (WCS_TEST_KILL_AT=%d replays it)\n", kill_at, kill_at);
  const std::string dir = tmp / "killed";
  const pid_t pid = Spawn(TrainArgv(scen, dir, "--checkpoint-every 1 --threads 2"), tmp / "err");
  ASSERT_GT(pid, 0);
  const bool caught = WaitForCheckpoint(pid, dir, kill_at);
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(caught) << "training ended before the checkpoint of iteration " << kill_at << ": " << ReadFile(tmp / "err");
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  const int at = CheckpointIteration(dir);
  EXPECT_GE(at, kill_at);
  EXPECT_LT(at, 24);
  EXPECT_FALSE(fs::exists(dir)) << "killed before the end: no result yet, --out appears whole at the end";
  // The checkpoint is renamed into place first, train.csv-so-far next: a kill between the two
  // leaves train.csv one checkpoint behind (here --checkpoint-every 1: one row), never ahead.
  const int rows = Lines(ReadFile(State(dir) + "/train.csv")) - 1;
  EXPECT_TRUE(rows == at || rows == at - 1) << "train.csv holds " << rows << " iterations, the checkpoint " << at;
  // Resume on one thread (the original ran on two): the scenario comes from DIR/scenario.yaml.
  const CommandResult resumed = RunWcs("train --resume '" + dir + "' --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  ExpectSameRun(tmp / "whole", dir);
  for (const auto& f : fs::directory_iterator(dir))
    EXPECT_EQ(f.path().filename().string().find(".tmp."), std::string::npos) << "stale temporary file " << f.path();
}

TEST(TrainResume, ActorCriticAndPpoRunsKilledWithSigkillResumeToTheBytesOfUninterruptedRuns) {
  // The critic's parameters, normalisation and Adam state travel in the checkpoint: a resumed run
  // (one thread; the killed one ran on two) ends with the bytes of an uninterrupted one.
  for (const std::string algorithm : {"actor-critic", "ppo"}) {
    TempDir tmp;
    const std::string scen = QuickScenario(tmp);
    WriteText(scen, ReadFile(scen) + "  algorithm: " + algorithm + "\n  critic_hidden: [16]\n  ppo_epochs: 2\n");
    const std::string quick = "'" + scen + "'";
    const CommandResult whole = RunWcs("train " + quick + kTrainArgs + " --threads 1 --out '" + tmp / "whole" + "'");
    ASSERT_EQ(whole.exit_code, 0) << whole.err;
    EXPECT_NE(ReadFile(tmp / "whole/scenario.yaml").find("algorithm: " + algorithm), std::string::npos);
    const int kill_at = 1 + static_cast<int>(std::random_device{}() % 20);
    std::printf("[ measure  ] %s: SIGKILL once the checkpoint of iteration %d exists\n", algorithm.c_str(), kill_at);
    const std::string dir = tmp / "killed";
    const pid_t pid = Spawn(TrainArgv(scen, dir, "--checkpoint-every 1 --threads 2"), tmp / "err");
    ASSERT_GT(pid, 0);
    const bool caught = WaitForCheckpoint(pid, dir, kill_at);
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    ASSERT_TRUE(caught) << ReadFile(tmp / "err");
    EXPECT_NE(ReadFile(State(dir) + "/checkpoint.json").find("\"critic\""), std::string::npos);
    const CommandResult resumed = RunWcs("train --resume '" + dir + "' --quiet --threads 1");
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    ExpectSameRun(tmp / "whole", dir);
  }
}

TEST(TrainResume, ADirichletHeadRunKilledWithSigkillResumesToTheBytesOfAnUninterruptedRun) {
  // learner.policy.head = dirichlet: the head travels in scenario.yaml (the run's configuration)
  // and policy.json; its draws are functions of (seed, iteration) like the Gaussian head's.
  TempDir tmp;
  const std::string scen = QuickScenario(tmp);
  WriteText(scen, ReadFile(scen) + "  policy:\n    head: dirichlet\n");
  const std::string quick = "'" + scen + "'";
  const CommandResult whole = RunWcs("train " + quick + kTrainArgs + " --threads 1 --out '" + tmp / "whole" + "'");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  EXPECT_NE(ReadFile(tmp / "whole/scenario.yaml").find("    head: dirichlet\n"), std::string::npos);
  EXPECT_NE(ReadFile(tmp / "whole/policy.json").find("\"head\": \"dirichlet\""), std::string::npos);
  const int kill_at = 1 + static_cast<int>(std::random_device{}() % 20);
  std::printf("[ measure  ] dirichlet: SIGKILL once the checkpoint of iteration %d exists\n", kill_at);
  const std::string dir = tmp / "killed";
  const pid_t pid = Spawn(TrainArgv(scen, dir, "--checkpoint-every 1 --threads 2"), tmp / "err");
  ASSERT_GT(pid, 0);
  const bool caught = WaitForCheckpoint(pid, dir, kill_at);
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ASSERT_TRUE(caught) << ReadFile(tmp / "err");
  const CommandResult resumed = RunWcs("train --resume '" + dir + "' --quiet --threads 1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  ExpectSameRun(tmp / "whole", dir);
}

TEST(TrainResume, APairedRolloutsRunKilledWithSigkillResumesToTheBytesOfAnUninterruptedRun) {
  // learner.baseline = paired (paper-noisy's default): the pairing is a function of the
  // iteration's episode indices, and the option travels in scenario.yaml (the run's
  // configuration), so a resumed run pairs its episodes as the uninterrupted one did.
  TempDir tmp;
  const std::string scen = QuickScenario(tmp);
  WriteText(scen, ReadFile(scen) + "  baseline: paired\n");
  const std::string quick = "'" + scen + "'";
  const CommandResult whole = RunWcs("train " + quick + kTrainArgs + " --threads 1 --out '" + tmp / "whole" + "'");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  EXPECT_NE(ReadFile(tmp / "whole/scenario.yaml").find("\n  baseline: paired\n"), std::string::npos);
  const int kill_at = 1 + static_cast<int>(std::random_device{}() % 20);
  std::printf("[ measure  ] paired: SIGKILL once the checkpoint of iteration %d exists\n", kill_at);
  const std::string dir = tmp / "killed";
  const pid_t pid = Spawn(TrainArgv(scen, dir, "--checkpoint-every 1 --threads 2"), tmp / "err");
  ASSERT_GT(pid, 0);
  const bool caught = WaitForCheckpoint(pid, dir, kill_at);
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ASSERT_TRUE(caught) << ReadFile(tmp / "err");
  const CommandResult resumed = RunWcs("train --resume '" + dir + "' --quiet --threads 1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  ExpectSameRun(tmp / "whole", dir);
}

TEST(TrainResume, SigtermCheckpointsExitsWithStatus143AndResumesWithTheGivenScenario) {
  TempDir tmp;
  const std::string scen = QuickScenario(tmp), quick = "'" + scen + "'";
  const CommandResult whole = RunWcs("train " + quick + kTrainArgs + " --out '" + tmp / "whole" + "'");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const std::string dir = tmp / "stopped";
  const pid_t pid = Spawn(TrainArgv(scen, dir, "--checkpoint-every 3"), tmp / "err");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitForCheckpoint(pid, dir, 3)) << ReadFile(tmp / "err");
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "SIGTERM is handled, not fatal";
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
  const std::string err = ReadFile(tmp / "err");
  EXPECT_EQ(Lines(err), 1) << err;  // the message alone: no progress line into a file
  EXPECT_NE(err.find("stopped by SIGTERM after"), std::string::npos) << err;
  EXPECT_NE(err.find("wcs train --resume " + dir), std::string::npos) << err;
  const int at = CheckpointIteration(dir);
  EXPECT_GE(at, 3);
  // Resume with the scenario and the same flags given again.
  const CommandResult resumed = RunWcs("train " + quick + kTrainArgs + " --resume '" + dir + "'");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  ExpectSameRun(tmp / "whole", dir);
}

TEST(TrainResume, AnotherScenarioOrChangedFlagsAreRefusedWithOneLine) {
  TempDir tmp;
  const std::string scen = QuickScenario(tmp), quick = "'" + scen + "'";
  const std::string dir = tmp / "run";
  const pid_t pid = Spawn(TrainArgv(scen, dir, "--checkpoint-every 2"), tmp / "err");
  ASSERT_TRUE(WaitForCheckpoint(pid, dir, 2)) << ReadFile(tmp / "err");
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  const std::string checkpoint = ReadFile(State(dir) + "/checkpoint.json");
  const std::pair<std::string, std::string> cases[] = {
      {"train '" + SourcePath("scenarios/paper-clean.yaml") + "'" + kTrainArgs, "name: paper-"},
      {"train " + quick + " --iterations 30 --episodes 100 --horizon 20 --seed 5 --quiet", "iterations: 24"},
      {"train " + quick + kTrainArgs + " --hidden 8", "hidden"},
      {"train --seed 6 --quiet", "seed: 5"}};
  for (const auto& [args, expected] : cases) {
    const CommandResult r = RunWcs(args + " --resume '" + dir + "'");
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("--resume: " + State(dir) + "/checkpoint.json was made with another scenario or other learner flags"),
              std::string::npos) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_EQ(ReadFile(State(dir) + "/checkpoint.json"), checkpoint) << "a refused resume leaves the checkpoint alone";
  }
  // A fresh run into the directory is refused without --force; --resume and --force exclude each other.
  const CommandResult fresh = RunWcs("train " + quick + kTrainArgs + " --out '" + dir + "'");
  EXPECT_EQ(fresh.exit_code, 2);
  EXPECT_NE(fresh.err.find("holds an interrupted run (" + State(dir) + "/checkpoint.json): continue it with --resume " + dir +
                           " or start over with --force"), std::string::npos) << fresh.err;
  EXPECT_EQ(RunWcs("train --resume '" + dir + "' --force").exit_code, 2);
  const CommandResult none = RunWcs("train --resume '" + tmp / "nothing-here" + "'");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("no checkpoint to resume from"), std::string::npos) << none.err;
  // With --force it starts over (and then finishes).
  const CommandResult forced = RunWcs("train " + quick + " --iterations 2 --episodes 50 --horizon 5 --quiet --force --out '" + dir + "'");
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(Lines(ReadFile(dir + "/train.csv")), 3);
  EXPECT_FALSE(fs::exists(dir + "/checkpoint.json"));
  EXPECT_FALSE(fs::exists(State(dir)));
}

TEST(OutputDirectories, EvaluateAndSimulateDoNotOverwriteEarlierResultsWithoutForce) {
  TempDir tmp;
  const std::string sim = "simulate " + Noisy() + " --episodes 20 --horizon 5 --out '" + tmp / "s" + "'";
  ASSERT_EQ(RunWcs(sim).exit_code, 0);
  const std::string before = ReadFile(tmp / "s/costs.csv");
  const CommandResult again = RunWcs(sim + " --seed 2");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_EQ(Lines(again.err), 1);
  EXPECT_NE(again.err.find("already holds"), std::string::npos) << again.err;
  EXPECT_EQ(ReadFile(tmp / "s/costs.csv"), before);
  EXPECT_EQ(RunWcs(sim + " --seed 2 --force").exit_code, 0);
  EXPECT_NE(ReadFile(tmp / "s/costs.csv"), before);
}

// Two scalar plants dx/dt = 50 x + u with a power budget of 1e-12: packets (almost) never arrive
// and u = u* = 0, so x_k = e^{5k} x_0 + noise. After 20 steps |x| ~ e^100 ~ 1e43 (finite); after
// 60 steps e^300 ~ 1e130 > 1e100, the divergence bound, for every episode.
const char* kUnstable = R"(name: overflow
sample_period: 0.1
dynamics: linear
power_budget: 1.0e-12
seed: 3
plant_defaults: {controller: {Q: 1.0, R: 0.1}, process_noise: 1.0, initial_state: 1.0, cost: 1.0}
plants:
  - generate: {count: 2, name: "u{i}", model: scalar, alpha: 50.0, beta: 1.0}
train: {episodes: 40, horizon: 60}
test: {episodes: 30, horizon: 60}
learner: {pretrain_iterations: 10}
)";

TEST(Divergence, OverflowingEpisodesAreCountedInSimulateAndEvaluateInsteadOfAveraged) {
  TempDir tmp;
  const std::string scen = tmp / "overflow.yaml";
  WriteText(scen, kUnstable);
  for (const auto& [horizon, diverged] : {std::pair{60, 30}, std::pair{20, 0}}) {
    const std::string out = tmp / ("s" + std::to_string(horizon));
    const CommandResult r = RunWcs("simulate '" + scen + "' --policy equal,control-aware --horizon " + std::to_string(horizon) +
                                   " --json --out '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json j = json::parse(r.out);  // valid JSON: no bare inf/nan
    for (const json& p : j["policies"]) {
      EXPECT_EQ(p["diverged"], diverged) << p.dump();
      if (diverged == 30) EXPECT_TRUE(p["mean"].is_null()) << "no mean over zero finite episodes: " << p.dump();
      else EXPECT_GT(p["mean"].get<double>(), 1e80);  // sum of e^{10 k} x_0^2 terms, still finite
    }
    const json summary = json::parse(ReadFile(out + "/summary.json"));
    EXPECT_EQ(summary["results"][0]["diverged"], diverged);
    // costs.csv marks every episode.
    std::istringstream csv(ReadFile(out + "/costs.csv"));
    std::string line;
    std::getline(csv, line);
    int marked = 0;
    while (std::getline(csv, line)) marked += line.substr(line.rfind(',') + 1) == "1";
    EXPECT_EQ(marked, diverged);
  }
}

TEST(Divergence, TrainingCountsDivergedEpisodesSkipsTheirUpdatesAndStopsAfterMaxBadSteps) {
  TempDir tmp;
  const std::string scen = tmp / "overflow.yaml";
  WriteText(scen, kUnstable);
  // Horizon 60: all 40 episodes of every batch diverge, so there is no gradient: each update is
  // skipped, and the third in a row stops training with status 1 and one line.
  const CommandResult r = RunWcs("train '" + scen + "' --iterations 6 --max-bad-steps 3 --quiet --out '" + tmp / "t" + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("training stopped after iteration 3 of 6: the last 3 updates were skipped"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("40 of 40 episodes of the last batch diverged"), std::string::npos) << r.err;
  // --out is not written (the run failed); its state beside it holds the iterations so far.
  EXPECT_FALSE(fs::exists(tmp / "t"));
  EXPECT_NE(r.err.find(State(tmp / "t") + "/train.csv holds the iterations so far"), std::string::npos) << r.err;
  const std::string csv = ReadFile(State(tmp / "t") + "/train.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "iteration,mean_cost,std_cost,grad_norm,exploration_std,learning_rate,diverged,skipped");
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    EXPECT_EQ(line.substr(line.size() - 5), ",40,1") << line;  // 40 diverged, update skipped
    EXPECT_NE(line.find(",inf,"), std::string::npos) << "no finite episode, no finite mean: " << line;
  }
  EXPECT_EQ(rows, 3);
  EXPECT_FALSE(fs::exists(tmp / "t/policy.json"));
  // Horizon 20: nothing diverges, nothing is skipped, and the summary says so.
  const CommandResult ok = RunWcs("train '" + scen + "' --iterations 3 --horizon 20 --quiet --out '" + tmp / "t20" + "'");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const json summary = json::parse(ReadFile(tmp / "t20/train-summary.json"));
  EXPECT_EQ(summary["diverged_episodes"], 0);
  EXPECT_EQ(summary["skipped_updates"], 0);
}

// CVODE failures become one line naming the plant, the episode, the time and CVODE's flag.
TEST(CvodeFailure, TooMuchWorkNamesPlantEpisodeTimeAndFlag) {
  TempDir tmp;
  std::string text = ReadFile(SourcePath("scenarios/pendulum-nonlinear.yaml"));
  const std::string from = "integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10}";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10, max_steps: 2}");
  WriteText(tmp / "s.yaml", text);
  const CommandResult r = RunWcs("simulate '" + tmp / "s.yaml" + "' --episodes 3 --horizon 5 --out '" + tmp / "o" + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_TRUE(std::regex_search(r.err, std::regex("plant 'pend1' at t = [0-9.e-]+ s: CV_TOO_MUCH_WORK \\(flag -1\\).*\\(episode 0, step 0\\)")))
      << r.err;
  EXPECT_FALSE(fs::exists(tmp / "o")) << "no partial output";
}

// An expression plant with x* = 0.1, u* = 0 and (almost) no power, so u = u* throughout:
//  - dx/dt = 100 (x^2 - 0.01) + u escapes to infinity in finite time (about 1 / (100 x_0) s) from
//    any x_0 > 0.1: CVODE's steps shrink to nothing (a convergence or error-test failure);
//  - dx/dt = sqrt(x) - sqrt(0.1) + u is NaN for x < 0, where episodes with x_0 < 0 start: the
//    right-hand side fails at CVODE's first call.
TEST(CvodeFailure, ARightHandSideThatEscapesOrTurnsNanNamesPlantEpisodeTimeAndFlag) {
  TempDir tmp;
  for (const auto& [f, flag] : {std::pair<std::string, std::string>{"100 * (x^2 - 0.01) + u", "CV_[A-Z_]+_FAIL[A-Z_]*"},
                                {"sqrt(x) - sqrt(0.1) + u", "CV_FIRST_RHSFUNC_ERR"}}) {
    SCOPED_TRACE(f);
    WriteText(tmp / "escape.yaml", R"(name: escape
sample_period: 0.1
dynamics: nonlinear
power_budget: 1.0e-12
seed: 2
plant_defaults: {controller: {Q: 1.0, R: 0.1}, process_noise: 0.0, initial_state: 0.01, cost: 1.0}
plants:
  - name: esc
    model: expression
    states: [x]
    inputs: [u]
    f: [")" + f + R"("]
    operating_point: {x: [0.1], u: [0.0]}
test: {episodes: 20, horizon: 10}
)");
    const CommandResult r = RunWcs("simulate '" + tmp / "escape.yaml" + "' --policy equal --out '" + tmp / "o" + "'");
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_TRUE(std::regex_search(r.err, std::regex("numerical failure: CVODE CVode failed for plant 'esc' at t = [0-9.e-]+ s: " + flag +
                                                     " \\(flag -[0-9]+\\).*\\(episode [0-9]+, step [0-9]+\\)")))
        << r.err;
    EXPECT_FALSE(fs::exists(tmp / "o")) << "no partial output";
  }
}

// tests/data/bad/policy: every broken policy file gives exit status 2 and one line naming the file
// and the offending key, and evaluate writes nothing.
TEST(BadPolicyFiles, EveryFileOfTheCorpusExitsTwoWithOneLineNamingFileAndKey) {
  std::istringstream manifest(ReadFile(TestDataPath("bad/policy/expectations.txt")));
  int checked = 0;
  for (std::string line; std::getline(manifest, line);) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t bar = line.find(" | ");
    ASSERT_NE(bar, std::string::npos) << line;
    const std::string file = line.substr(0, bar), expected = line.substr(bar + 3);
    SCOPED_TRACE(file);
    const std::string path = TestDataPath("bad/policy/" + file);
    ASSERT_TRUE(fs::exists(path));
    TempDir tmp;
    const CommandResult r = RunWcs("evaluate " + Noisy() + " --policy-file '" + path + "' --episodes 10 --out '" + tmp / "out" + "'" +
                                   (file == "other_scenario.json" ? "" : " --allow-other-scenario"));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(path + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out"));
    ++checked;
  }
  EXPECT_GE(checked, 20);
  int files = 0;
  for (const auto& e : fs::directory_iterator(TestDataPath("bad/policy"))) files += e.path().extension() == ".json";
  EXPECT_EQ(files, checked) << "every file of tests/data/bad/policy is listed in expectations.txt";
}

// Flags of the reliability features: one line naming the flag, exit status 2, nothing written.
TEST(BadFlags, CheckpointResumeAndBadStepFlagsExitTwoNamingTheFlag) {
  TempDir tmp;
  const std::pair<std::string, std::string> cases[] = {
      {"train " + Noisy() + " --checkpoint-every -1 --out '" + tmp / "o" + "'", "--checkpoint-every must be in [0, 1e7], got -1"},
      {"train " + Noisy() + " --max-bad-steps -2 --out '" + tmp / "o" + "'", "--max-bad-steps must be in [0, 1e7], got -2"},
      {"train " + Noisy() + " --max-bad-steps many --out '" + tmp / "o" + "'", "max-bad-steps"},
      {"train " + Noisy(), "'--out' is required"},
      {"train --out '" + tmp / "o" + "'", "'--scenario' is required"},
      {"train --resume '" + tmp / "o" + "' --out '" + tmp / "p" + "'", "--out: expected the --resume directory"},
      {"train --resume '" + tmp / "o" + "' --force", "--resume and --force exclude each other"},
      {"evaluate " + Noisy() + " --policy-file x.json --episodes 0", "--episodes must be in [1, 1e8], got 0"},
      {"evaluate " + Noisy() + " --policy-file x.json --threads 0", "--threads must be in [1, 1024], got 0"},
      {"evaluate " + Noisy() + " --policy-file x.json --force --horizon 0", "--horizon must be in [1, 1e7], got 0"},
      {"reproduce paper-noisy --test-episodes 0 --out '" + tmp / "o" + "'", "--test-episodes must be in [1, 1e7]"},
      {"train " + Noisy() + " --hidden 0,4 --out '" + tmp / "o" + "'", "--hidden"},
      {"train " + Noisy() + " --architecture tree --out '" + tmp / "o" + "'", "--architecture: expected central, per-plant or deep-set, got 'tree'"},
      {"train " + Noisy() + " --precision half --out '" + tmp / "o" + "'", "--precision: expected float64 or float32, got 'half'"}};
  for (const auto& [args, expected] : cases) {
    const CommandResult r = RunWcs(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(tmp / "o")) << args;
  }
}

// Every output records the seed, the resolved scenario's hash and the program version; evaluate's
// files are byte-identical for 1 and 2 threads.
TEST(ReproducibilityRecords, EveryOutputRecordsSeedScenarioHashAndVersion) {
  TempDir tmp;
  const std::string scen = QuickScenario(tmp), quick = "'" + scen + "'";
  const CommandResult version = RunWcs("--version");
  ASSERT_EQ(version.exit_code, 0);
  const std::string v = version.out.substr(4, version.out.size() - 5);  // "wcs X\n"
  ASSERT_EQ(RunWcs("train " + quick + " --iterations 2 --episodes 40 --horizon 5 --seed 13 --quiet --out '" + tmp / "t" + "'").exit_code, 0);
  const json policy = json::parse(ReadFile(tmp / "t/policy.json"));
  const std::string hash = policy["scenario_hash"];
  EXPECT_EQ(hash.size(), 16u);
  EXPECT_EQ(policy["seed"], 13);
  EXPECT_EQ(policy["wcs_version"], v);
  const json train = json::parse(ReadFile(tmp / "t/train-summary.json"));
  EXPECT_EQ(train["scenario_hash"], hash);
  EXPECT_EQ(train["seed"], 13);
  EXPECT_EQ(train["wcs_version"], v);
  EXPECT_NE(ReadFile(tmp / "t/scenario.yaml").find("seed: 13"), std::string::npos);
  for (int threads : {1, 2}) {
    const std::string out = tmp / ("e" + std::to_string(threads));
    ASSERT_EQ(RunWcs("evaluate " + quick + " --policy-file '" + tmp / "t/policy.json" + "' --episodes 150 --seed 21 --threads " +
                     std::to_string(threads) + " --out '" + out + "'").exit_code, 0);
  }
  for (const char* f : {"eval.csv", "summary.json", "scenario.yaml"})
    EXPECT_TRUE(ReadFile(tmp / ("e1/" + std::string(f))) == ReadFile(tmp / ("e2/" + std::string(f)))) << f << " depends on --threads";
  const json ev = json::parse(ReadFile(tmp / "e1/summary.json"));
  EXPECT_EQ(ev["scenario_hash"], hash) << "the seed is not part of the hash: same physics";
  EXPECT_EQ(ev["seed"], 21);
  EXPECT_EQ(ev["policy_training_seed"], 13);
  EXPECT_EQ(ev["policy_scenario_hash"], hash);
  EXPECT_EQ(ev["wcs_version"], v);
  ASSERT_EQ(RunWcs("simulate " + quick + " --episodes 20 --horizon 5 --seed 8 --out '" + tmp / "s" + "'").exit_code, 0);
  const json sim = json::parse(ReadFile(tmp / "s/summary.json"));
  EXPECT_EQ(sim["scenario_hash"], hash);
  EXPECT_EQ(sim["seed"], 8);
  EXPECT_EQ(sim["wcs_version"], v);
  // Another physics, another hash.
  ASSERT_EQ(RunWcs("simulate '" + SourcePath("scenarios/paper-clean.yaml") + "' --episodes 5 --horizon 3 --out '" + tmp / "c" + "'").exit_code, 0);
  EXPECT_NE(json::parse(ReadFile(tmp / "c/summary.json"))["scenario_hash"], hash);
}

}  // namespace
}  // namespace wcs::testing

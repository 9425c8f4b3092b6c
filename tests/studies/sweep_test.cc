// wcs sweep: the numbers of a point equal `wcs simulate` of the same scenario and seed; shards are
// disjoint, cover the runs and merge into the unsharded sweep.csv; a sweep killed with SIGKILL
// (from outside at a random moment, and between a run's results and its done marker) resumes to
// every run exactly once; MPI ranks give the same rows as one process; a changed sweep file is
// refused without --force; every bad sweep file fails with one line naming file, line and key;
// every example in scenarios/sweeps runs in a reduced size.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/test_support.h"

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  return out;
}

// sweep.csv as rows keyed by run index, without the timing columns (train_seconds, seconds).
std::map<int, std::vector<std::string>> Rows(const std::string& csv_path, std::vector<std::string>* header = nullptr) {
  std::istringstream in(ReadFile(csv_path));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> h = Split(line);
  if (header) *header = h;
  std::map<int, std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> r = Split(line);
    r.resize(h.size() - 2);
    const int run = std::stoi(r[0]);
    EXPECT_EQ(rows.count(run), 0u) << "run " << run << " twice in " << csv_path;
    rows[run] = r;
  }
  return rows;
}

int CountDone(const std::string& dir) {
  int n = 0;
  if (!fs::exists(dir + "/runs")) return 0;
  for (const auto& e : fs::recursive_directory_iterator(dir + "/runs"))
    if (e.path().filename() == "done" && e.path().string().find(".tmp-") == std::string::npos) ++n;  // not in a staging folder
  return n;
}

// A small baselines sweep over a 2-plant scenario: 3 x 2 grid, 2 seeds = 12 runs.
struct SmallSweep {
  TempDir dir;
  std::string sweep;
  explicit SmallSweep(int episodes = 40) {
    Write(dir / "base.yaml", R"(sample_period: 0.1
power_budget: 3
seed: 5
plants:
  - name: a
    model: scalar
    alpha: 1.2
  - name: b
    model: scalar
    alpha: 0.8
observation: {state_variance: 0.2}
test: {episodes: 40, horizon: 20}
)");
    sweep = dir / "small.yaml";
    Write(sweep, "base: base.yaml\nrun: baselines\ngrid:\n  power_budget: [2, 4, 8]\n"
                 "zip:\n  plants[0].alpha: [1.1, 1.4]\n  plants[1].alpha: [0.6, 0.9]\nseeds: 2\n"
                 "set:\n  test.episodes: " + std::to_string(episodes) + "\n");
  }
  std::string Run(const std::string& out, const std::string& extra = "") const {
    const auto r = RunWcs("sweep '" + sweep + "' --out '" + out + "' --quiet --no-figures " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out;
  }
};

TEST(Sweep, PointsMatchSimulateOfTheSameScenarioAndSeed) {
  SmallSweep s;
  const std::string out = s.dir / "out";
  s.Run(out, "--jobs 2");
  std::vector<std::string> header;
  const auto rows = Rows(out + "/sweep.csv", &header);
  ASSERT_EQ(rows.size(), 12u);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  // Point 3 is power_budget 4 with the second zip values; its seeds are 5 and 6 (scenario seed + k).
  for (int run : {6, 7}) {
    const auto& r = rows.at(run);
    ASSERT_EQ(r[col("power_budget")], "4");
    ASSERT_EQ(r[col("plants[0].alpha")], "1.4");
    const auto sim = RunWcs("simulate '" + s.dir / "base.yaml" + "' --set power_budget=4 --set plants[0].alpha=1.4 "
                            "--set plants[1].alpha=0.9 --policy equal,control-aware,myopic-optimal --seed " + r[col("seed")] +
                            " --json");
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const auto j = nlohmann::json::parse(sim.out);
    for (const auto& p : j.at("policies")) {
      const std::string name = p.at("policy");
      EXPECT_DOUBLE_EQ(std::stod(r[col(name + ".mean")]), p.at("mean").get<double>()) << name;
      EXPECT_DOUBLE_EQ(std::stod(r[col(name + ".std_error")]), p.at("std_error").get<double>()) << name;
      // The statistics columns are those of simulate (same episodes, seed and reference).
      EXPECT_DOUBLE_EQ(std::stod(r[col(name + ".mean_ci_lower")]), p.at("mean_ci").at(0).get<double>()) << name;
      EXPECT_DOUBLE_EQ(std::stod(r[col(name + ".paired_ratio_ci_upper")]), p.at("paired").at("ratio_ci").at(1).get<double>())
          << name;
    }
    EXPECT_DOUBLE_EQ(std::stod(r[col("control-aware.ratio_to_control_aware")]), 1.0);
  }
  EXPECT_EQ(rows.at(6)[col("seed")], "5");
  EXPECT_EQ(rows.at(7)[col("seed")], "6");
  // Resolved scenario in the point folder.
  EXPECT_NE(ReadFile(out + "/runs/p003_power_budget-4_plants0.alpha-1.4_plants1.alpha-0.9/seed-6/scenario.yaml")
                .find("power_budget: 4"),
            std::string::npos);
  // Rerunning does nothing and gives the same file.
  const std::string before = ReadFile(out + "/sweep.csv");
  s.Run(out);
  EXPECT_EQ(ReadFile(out + "/sweep.csv"), before);
}

TEST(Sweep, EveryMergeWritesASelfContainedReportWithTheTablesFiguresAndSweepFile) {
  SmallSweep s;
  const std::string out = s.dir / "out";
  const auto r = RunWcs("sweep '" + s.sweep + "' --out '" + out + "' --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out + "/report.html"));
  std::string html = ReadFile(out + "/report.html");
  for (const char* id : {"run", "status", "summary", "runs", "sweep-file", "scenario"})
    EXPECT_NE(html.find(std::string("id=\"") + id + "\""), std::string::npos) << id;
  EXPECT_NE(html.find("<code>wcs sweep " + s.sweep), std::string::npos);
  EXPECT_NE(html.find("12 of 12"), std::string::npos);
  EXPECT_NE(html.find("power_budget: [2, 4, 8]"), std::string::npos);  // the sweep file
  for (std::size_t at = html.find("src=\""); at != std::string::npos; at = html.find("src=\"", at + 1))
    EXPECT_EQ(html.compare(at, 10, "src=\"data:"), 0) << html.substr(at, 40);
  EXPECT_EQ(html.find("id=\"fig-sweep-cost\"") != std::string::npos, fs::exists(out + "/sweep-cost.png"));
  // --merge rewrites it, naming its own command line; without figures none is embedded.
  ASSERT_EQ(RunWcs("sweep --merge '" + out + "' --no-figures").exit_code, 0);
  html = ReadFile(out + "/report.html");
  EXPECT_NE(html.find("<code>wcs sweep --merge " + out), std::string::npos);
  EXPECT_EQ(html.find("<figure"), std::string::npos);
  EXPECT_NE(html.find("id=\"summary\""), std::string::npos);
}

TEST(Sweep, ShardsAreDisjointCoverTheRunsAndMergeIntoTheUnshardedResult) {
  SmallSweep s;
  const std::string whole = s.dir / "whole", sharded = s.dir / "sharded";
  s.Run(whole);
  std::set<int> seen;
  for (int i = 0; i < 3; ++i) {
    const int before = CountDone(sharded);
    s.Run(sharded, "--shard " + std::to_string(i) + "/3");
    // The shard did its own runs (index % 3 == i) and nothing else.
    const auto rows = Rows(sharded + "/sweep.csv");
    EXPECT_EQ(CountDone(sharded) - before, 4);
    for (const auto& [run, r] : rows)
      if (!seen.count(run)) {
        EXPECT_EQ(run % 3, i) << "run " << run << " appeared after shard " << i;
        seen.insert(run);
      }
    const auto status = RunWcs("sweep --status '" + sharded + "' --shards 3");
    EXPECT_NE(status.out.find("shard " + std::to_string(i) + "/3: done 4/4"), std::string::npos) << status.out;
  }
  EXPECT_EQ(seen.size(), 12u);
  const auto merge = RunWcs("sweep --merge '" + sharded + "' --no-figures");
  EXPECT_EQ(merge.exit_code, 0) << merge.err;
  EXPECT_EQ(Rows(sharded + "/sweep.csv"), Rows(whole + "/sweep.csv"));
}

TEST(Sweep, KilledWithSigkillAndRerunFinishesWithEveryRunOnce) {
  SmallSweep s(/*episodes=*/400);  // slow enough (~0.1 s a run) to be killed part-way
  const std::string clean = s.dir / "clean", killed = s.dir / "killed";
  s.Run(clean);
  // From outside: start, wait for the third done marker, SIGKILL the process.
  const std::string cmd = "'" + std::string(WCS_BINARY) + "' sweep '" + s.sweep + "' --out '" + killed +
                          "' --quiet --no-figures >/dev/null 2>&1 & echo $! > '" + s.dir / "pid" + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto start = std::chrono::steady_clock::now();
  while (CountDone(killed) < 3 && std::chrono::steady_clock::now() - start < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const std::string pid = ReadFile(s.dir / "pid");
  ASSERT_EQ(std::system(("kill -9 " + pid).c_str()), 0) << "the sweep had already finished";
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const int done_when_killed = CountDone(killed);
  EXPECT_GE(done_when_killed, 3);
  EXPECT_LT(done_when_killed, 12) << "killed too late to test anything";
  const auto status = RunWcs("sweep --status '" + killed + "'");
  EXPECT_NE(status.out.find("done " + std::to_string(done_when_killed) + ", failed 0, pending " +
                            std::to_string(12 - done_when_killed)),
            std::string::npos)
      << status.out;
  s.Run(killed);
  EXPECT_EQ(Rows(killed + "/sweep.csv"), Rows(clean + "/sweep.csv"));

  // Deterministically between results and marker: run 4 dies after writing row.csv.
  const std::string hooked = s.dir / "hooked";
  const std::string crash = "WCS_SWEEP_TEST_KILL_BEFORE_DONE=4 '" + std::string(WCS_BINARY) + "' sweep '" + s.sweep +
                            "' --out '" + hooked + "' --quiet --no-figures >/dev/null 2>&1";
  const int st = std::system(crash.c_str());
  EXPECT_TRUE(WIFSIGNALED(st) || (WIFEXITED(st) && WEXITSTATUS(st) == 128 + 9)) << st;
  // The run is staged beside its folder (runs/POINT/.seed-5.tmp-PID) and put in place whole at the
  // end: killed before that, its folder does not exist; the staging folder is left, uncounted.
  const std::string point = hooked + "/runs/p002_power_budget-4_plants0.alpha-1.1_plants1.alpha-0.6";
  EXPECT_FALSE(fs::exists(point + "/seed-5"));
  int staged = 0;
  for (const auto& e : fs::directory_iterator(point))
    if (e.path().filename().string().rfind(".seed-5.tmp-", 0) == 0) {
      ++staged;
      EXPECT_TRUE(fs::exists(e.path() / "row.csv"));
      EXPECT_FALSE(fs::exists(e.path() / "done"));
    }
  EXPECT_EQ(staged, 1);
  EXPECT_EQ(CountDone(hooked), 4);  // runs 0-3 (one job: in index order)
  s.Run(hooked);
  EXPECT_EQ(Rows(hooked + "/sweep.csv"), Rows(clean + "/sweep.csv"));
  for (const auto& e : fs::recursive_directory_iterator(hooked + "/runs"))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << "stale staging folder " << e.path();
}

TEST(Sweep, AChangedSweepIsRefusedWithoutForce) {
  SmallSweep s;
  const std::string out = s.dir / "out";
  s.Run(out);
  const auto before = Rows(out + "/sweep.csv");
  const auto changed = RunWcs("sweep '" + s.sweep + "' --out '" + out + "' --quiet --set test.horizon=10");
  EXPECT_EQ(changed.exit_code, 2);
  EXPECT_NE(changed.err.find("plan.json: this folder holds a different sweep"), std::string::npos) << changed.err;
  EXPECT_EQ(std::count(changed.err.begin(), changed.err.end(), '\n'), 1);
  const auto forced = RunWcs("sweep '" + s.sweep + "' --out '" + out + "' --quiet --no-figures --force --set test.horizon=10");
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  // Every run's inputs changed, so every run was redone: the rows are those of a fresh sweep
  // with the same override, and differ from the old ones.
  const auto after = Rows(out + "/sweep.csv");
  ASSERT_EQ(after.size(), 12u);
  for (const auto& [run, row] : after) EXPECT_NE(row, before.at(run)) << run;
  s.Run(s.dir / "fresh", "--set test.horizon=10");
  EXPECT_EQ(after, Rows(s.dir / "fresh/sweep.csv"));
}

#ifdef WCS_TEST_MPIEXEC
TEST(Sweep, MpiRanksGiveTheSameRowsAsOneProcess) {
  SmallSweep s;
  const std::string local = s.dir / "local", mpi = s.dir / "mpi";
  s.Run(local);
  const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 '" WCS_TEST_MPIEXEC
                          "' --oversubscribe -n 2 '" + std::string(WCS_BINARY) + "' sweep '" + s.sweep + "' --out '" +
                          mpi + "' --no-figures > '" + s.dir / "mpi.log" + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << ReadFile(s.dir / "mpi.log");
  EXPECT_EQ(Rows(mpi + "/sweep.csv"), Rows(local + "/sweep.csv"));
  // Both ranks worked (rank 1 took runs from rank 0).
  EXPECT_NE(ReadFile(s.dir / "mpi.log").find("rank 1 runs/"), std::string::npos) << ReadFile(s.dir / "mpi.log");
}
#endif

TEST(Sweep, BadSweepFilesFailWithOneLineNamingFileLineAndKey) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(TestDataPath("bad/sweeps")))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  EXPECT_GE(files.size(), 15u);
  TempDir out;
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    std::istringstream lines(ReadFile(f));
    std::string first, second;
    std::getline(lines, first);
    std::getline(lines, second);
    ASSERT_EQ(first.rfind("# expect: ", 0), 0u);
    const std::string expect = first.substr(10);
    const auto r = RunWcs("sweep '" + f + "' --out '" + out / "o" + "'");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const std::string head = "wcs sweep: error: " + f + ":";
    ASSERT_EQ(r.err.rfind(head, 0), 0u) << r.err;
    if (second.rfind("# line: ", 0) == 0) {
      EXPECT_EQ(r.err.rfind(head + second.substr(8) + ": ", 0), 0u) << r.err;
    }
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out / "o")) << "nothing is written for a bad sweep";
  }
}

// Every example sweep, reduced: one seed, tiny training and test sizes.
TEST(Sweep, EveryExampleSweepRunsInAReducedSize) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(SourcePath("scenarios/sweeps"))) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    SCOPED_TRACE(e.path().string());
    TempDir out;
    const auto r = RunWcs("sweep '" + e.path().string() + "' --out '" + out / "o" + "' --quiet --no-figures --jobs 2 --seeds 1 "
                          "--set test.episodes=4 --set test.horizon=5 --set learner.iterations=2 --set learner.episodes=4 "
                          "--set learner.pretrain_iterations=5");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto status = RunWcs("sweep --status '" + out / "o" + "'");
    EXPECT_NE(status.out.find("pending 0"), std::string::npos) << status.out;
    std::istringstream csv(ReadFile(out / "o/sweep.csv"));
    std::string line;
    int rows = -1;
    while (std::getline(csv, line)) ++rows;
    EXPECT_GE(rows, 2);
  }
  EXPECT_GE(n, 2);
}

}  // namespace
}  // namespace wcs::testing

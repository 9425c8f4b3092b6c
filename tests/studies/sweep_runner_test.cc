// Running a sweep on this machine: a shard's pending runs run by a pool of jobs and merged, the
// progress lines, a failed run recorded as error.txt without stopping the others.

#include "wcs/studies/sweep_runner.h"

#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace wcs::studies {
namespace {

namespace fs = std::filesystem;
using wcs::testing::TempDir;

// A baselines sweep over a 2-plant scenario: 3 points, 2 seeds = 6 runs.
SweepPlan SmallPlan(const TempDir& dir) {
  std::ofstream(dir / "base.yaml") << "sample_period: 0.1\npower_budget: 3\nseed: 5\nplants:\n"
                                      "  - {name: a, model: scalar, alpha: 1.2}\n  - {name: b, model: scalar, alpha: 0.8}\n"
                                      "test: {episodes: 10, horizon: 10}\n";
  std::ofstream(dir / "small.yaml") << "base: base.yaml\nrun: baselines\ngrid:\n  power_budget: [2, 4, 8]\nseeds: 2\n";
  return PlanSweep(LoadSweep(dir / "small.yaml", {}));
}

TEST(RunSweepLocally, RunsTheShardsPendingRunsWithJobsAndMerges) {
  TempDir tmp;
  const SweepPlan plan = SmallPlan(tmp);
  ASSERT_EQ(plan.runs.size(), 6u);
  const std::string out = tmp / "out";
  LocalSweepOptions o;
  o.shard = 0;
  o.shards = 2;
  o.jobs = 2;
  o.figures = false;
  std::vector<std::string> lines;
  const LocalSweepResult r = RunSweepLocally(out, plan, o, [&](const std::string& line, bool failure) {
    EXPECT_FALSE(failure) << line;
    lines.push_back(line);
  });
  EXPECT_EQ(r.failed, 0);
  EXPECT_EQ(r.done, 3);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0].find("sweep "), 0u);
  EXPECT_NE(lines[0].find(": 6 runs (shard 0/2), 0 already done, 3 to run (2 jobs x 1 threads)"), std::string::npos) << lines[0];
  for (int k = 1; k <= 3; ++k) EXPECT_EQ(lines[k].find("[" + std::to_string(k) + "/3] runs/"), 0u) << lines[k];
  EXPECT_TRUE(fs::exists(out + "/sweep.csv"));
  int already = -1;
  EXPECT_TRUE(PendingRuns(out, plan, 0, 2, &already).empty());
  EXPECT_EQ(already, 3);
  const std::vector<SweepRun> rest = PendingRuns(out, plan, 1, 2, &already);
  EXPECT_EQ(already, 0);
  ASSERT_EQ(rest.size(), 3u);
  for (const SweepRun& run : rest) EXPECT_EQ(run.index % 2, 1);
}

TEST(RunAndRecord, AFailedRunLeavesErrorTxtAndTheLineSaysFailed) {
  TempDir tmp;
  const SweepPlan plan = SmallPlan(tmp);
  const std::string out = tmp / "out";
  PrepareSweepDirectory(out, plan, false);
  const SweepRun& run = plan.runs[0];
  // The base scenario is gone by the time the run starts: it fails loading it (a failure of the
  // run, not of the disk: recorded in error.txt, and the sweep would go on).
  fs::remove(tmp / "base.yaml");
  const RunOutcome o = RunAndRecord(out, plan, run, 1);
  ASSERT_FALSE(o.error.empty());
  EXPECT_FALSE(o.write_failure);
  EXPECT_EQ(wcs::testing::ReadFile(out + "/" + run.dir + "/error.txt"), o.error + "\n");
  EXPECT_FALSE(RunIsDone(out, run.dir, run.hash));
  EXPECT_EQ(RunLine(1, 6, " rank 2", run, o), "[1/6] rank 2 " + run.dir + ": FAILED: " + o.error);
  RunOutcome ok;
  ok.seconds = 1.23456;
  EXPECT_EQ(RunLine(2, 6, "", run, ok), "[2/6] " + run.dir + ": done in 1.234 s");
}

}  // namespace
}  // namespace wcs::studies

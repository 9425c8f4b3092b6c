#include "wcs/studies/sweep_runner.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "wcs/formats/output.h"

namespace wcs::studies {

std::vector<SweepRun> PendingRuns(const std::string& dir, const SweepPlan& plan, int shard, int shards, int* already) {
  std::vector<SweepRun> todo;
  *already = 0;
  for (const SweepRun& r : plan.runs) {
    if (!InShard(r, shard, shards)) continue;
    if (RunIsDone(dir, r.dir, r.hash)) ++*already;
    else todo.push_back(r);
  }
  return todo;
}

RunOutcome RunAndRecord(const std::string& dir, const SweepPlan& plan, const SweepRun& run, int threads) {
  RunOutcome o;
  try {
    o.seconds = ExecuteRun(dir, plan, run, threads);
  } catch (const formats::WriteError& e) {
    o.error = e.what();
    o.write_failure = true;  // the disk, not the run: no error.txt (it could not be written either)
  } catch (const std::exception& e) {
    o.error = e.what();
    try {
      formats::EnsureDirectory(dir + "/" + run.dir);
      formats::WriteFileAtomic(dir + "/" + run.dir + "/error.txt", o.error + "\n");
    } catch (const std::exception&) {
    }
  }
  return o;
}

std::string RunLine(int finished, int total, const std::string& who, const SweepRun& run, const RunOutcome& outcome) {
  return "[" + std::to_string(finished) + "/" + std::to_string(total) + "]" + who + " " + run.dir + ": " +
         (outcome.error.empty() ? "done in " + std::to_string(outcome.seconds).substr(0, 5) + " s" : "FAILED: " + outcome.error);
}

LocalSweepResult RunSweepLocally(const std::string& dir, const SweepPlan& plan, const LocalSweepOptions& options,
                                 const std::function<void(const std::string& line, bool failure)>& progress) {
  PrepareSweepDirectory(dir, plan, options.force);
  int already = 0;
  const std::vector<SweepRun> todo = PendingRuns(dir, plan, options.shard, options.shards, &already);
  std::mutex print;
  if (progress)
    progress("sweep " + plan.spec.name + ": " + std::to_string(plan.runs.size()) + " runs" +
                 (options.shards > 1 ? " (shard " + std::to_string(options.shard) + "/" + std::to_string(options.shards) + ")" : "") +
                 ", " + std::to_string(already) + " already done, " + std::to_string(todo.size()) + " to run (" +
                 std::to_string(options.jobs) + " jobs x " + std::to_string(options.threads) + " threads)",
             false);
  std::atomic<std::size_t> next{0};
  std::atomic<int> failed{0};
  std::atomic<bool> stop{false};
  std::string write_failure;  // the first, under `print`
  int finished = 0;
  auto worker = [&] {
    for (std::size_t k; !stop && (k = next++) < todo.size();) {
      const RunOutcome o = RunAndRecord(dir, plan, todo[k], options.threads);
      if (!o.error.empty()) ++failed;
      const std::lock_guard<std::mutex> lock(print);
      if (o.write_failure) {
        // A full disk fails every run after it: the sweep stops, the done runs stay done.
        if (write_failure.empty()) write_failure = o.error;
        stop = true;
        continue;
      }
      ++finished;
      if (progress) progress(RunLine(finished, static_cast<int>(todo.size()), "", todo[k], o), !o.error.empty());
    }
  };
  std::vector<std::thread> pool;
  for (int j = 1; j < std::min<int>(options.jobs, static_cast<int>(todo.size())); ++j) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (!write_failure.empty()) throw std::runtime_error(write_failure);
  LocalSweepResult r;
  r.done = MergeSweep(dir, options.figures, options.command_line);
  r.failed = failed;
  return r;
}

}  // namespace wcs::studies

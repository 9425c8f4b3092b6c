// wcs sweep: a scenario over a grid of parameter values and replicate seeds (docs/sweeps.md).
// Runs are executed by --jobs worker threads (studies::RunSweepLocally), split into --shard i/N
// for job arrays, or handed out by rank 0 to the ranks of an MPI job (`mpirun -n K wcs sweep ...`,
// WCS_MPI builds): the MPI transport stays here, the work of each run is studies::RunAndRecord.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#ifdef WCS_HAVE_MPI
#include <mpi.h>
#endif

#include "app/cli_util.h"
#include "app/commands.h"
#include "app/progress.h"
#include "wcs/common/check.h"
#include "wcs/formats/output.h"
#include "wcs/studies/sweep.h"
#include "wcs/studies/sweep_runner.h"

namespace wcs::app {

namespace {

struct Shard {
  int index = 0;
  int count = 1;
};

Shard ParseShard(const std::string& text) {
  Shard s;
  const std::size_t slash = text.find('/');
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) {
    try {
      std::size_t a = 0, b = 0;
      s.index = std::stoi(text.substr(0, slash), &a);
      s.count = std::stoi(text.substr(slash + 1), &b);
      ok = a == slash && b == text.size() - slash - 1 && s.count >= 1 && s.count <= 100000 && s.index >= 0 &&
           s.index < s.count;
    } catch (const std::exception&) {
      ok = false;
    }
  }
  WCS_REQUIRE(ok, "--shard: expected i/N with 0 <= i < N (e.g. 0/4 for the first of four shards), got '" << text << "'");
  return s;
}

// The locks of a sweep run (docs/reliability.md, "Locks"): the whole sweep holds
// PARENT/.NAME.lock exclusively; shard i/N holds it shared and PARENT/.NAME.shard-i-of-N.lock
// exclusively, so the shards of one sweep run side by side while a second run of the same work
// (the whole sweep, or the same shard) is refused at once.
struct SweepLocks {
  std::unique_ptr<formats::FileLock> folder, shard;
};

SweepLocks LockSweep(const std::string& dir, const Shard& shard) {
  formats::EnsureDirectory(std::filesystem::path(formats::BesidePath(dir, "")).parent_path().string());
  const bool sharded = shard.count > 1;
  auto busy = [&](const std::string& lock, const std::string& what) {
    return InputError("--out: '" + dir + "' is in use by another wcs sweep run" + what + " (it holds the lock " + lock +
                      "); wait for it to end or choose another --out");
  };
  SweepLocks locks;
  const std::string folder = formats::BesidePath(dir, ".lock");
  locks.folder = std::make_unique<formats::FileLock>(
      folder, sharded ? formats::FileLock::Mode::kShared : formats::FileLock::Mode::kExclusive, /*wait=*/false);
  if (!locks.folder->held()) throw busy(folder, "");
  if (sharded) {
    const std::string name = std::to_string(shard.index) + "-of-" + std::to_string(shard.count);
    const std::string lock = formats::BesidePath(dir, ".shard-" + name + ".lock");
    locks.shard = std::make_unique<formats::FileLock>(lock, formats::FileLock::Mode::kExclusive, /*wait=*/false);
    if (!locks.shard->held()) throw busy(lock, " of shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count));
  }
  return locks;
}

int RunLocal(const std::string& dir, const studies::SweepPlan& plan, const Shard& shard, int jobs, int threads, bool force,
             bool quiet, bool figures, const std::string& command_line) {
  const SweepLocks locks = LockSweep(dir, shard);
  studies::LocalSweepOptions o;
  o.shard = shard.index;
  o.shards = shard.count;
  o.jobs = jobs;
  o.threads = threads;
  o.force = force;
  o.figures = figures;
  o.command_line = command_line;
  // On a terminal one line redrawn: runs finished of those to run, elapsed, ETA, the last run;
  // failures are printed whatever stderr is.
  ProgressLine bar("sweep " + plan.spec.name, 0, ShowProgress(quiet));
  const studies::LocalSweepResult r = studies::RunSweepLocally(dir, plan, o, [&bar](const std::string& line, bool failure) {
    int finished = 0, total = 0;
    if (failure && !bar.enabled()) std::fprintf(stderr, "%s\n", line.c_str());
    else if (failure) bar.Message(line);
    else if (std::sscanf(line.c_str(), "[%d/%d]", &finished, &total) == 2) {
      bar.SetTotal(total);
      bar.Update(finished, line.substr(line.find(']') + 1));
    } else {
      bar.Message(line);
    }
  });
  bar.Finish();
  if (!quiet)
    std::printf("sweep %s: %d of %zu runs done%s; %s/sweep.csv\n", plan.spec.name.c_str(), r.done, plan.runs.size(),
                r.failed ? (", " + std::to_string(r.failed) + " failed (see --status)").c_str() : "", dir.c_str());
  return r.failed ? 1 : 0;
}

#ifdef WCS_HAVE_MPI

// One run of the MPI transport: studies::RunAndRecord, its line printed under `print`.
bool RunOne(const std::string& dir, const studies::SweepPlan& plan, const studies::SweepRun& run, int threads, bool quiet,
            std::mutex& print, int* finished, int total, const std::string& who) {
  const studies::RunOutcome o = studies::RunAndRecord(dir, plan, run, threads);
  const std::lock_guard<std::mutex> lock(print);
  ++*finished;
  // Under mpirun a rank's stderr is a pipe to mpirun even when the user's is a terminal, so the
  // run lines are printed as before 0.2.0 (they are also the log of which rank ran what).
  if (!quiet || !o.error.empty()) std::fprintf(stderr, "%s\n", studies::RunLine(*finished, total, who, run, o).c_str());
  return o.error.empty();
}

bool UnderMpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

constexpr int kTagRequest = 1, kTagTask = 2;

// Waits for a request without spinning a core (the ranks share the machine with the workers).
void Wait(MPI_Request* req) {
  int flag = 0;
  while (true) {
    MPI_Test(req, &flag, MPI_STATUS_IGNORE);
    if (flag) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// Rank 0 hands out run indices on request (one int: the asking rank's thread count) and works
// on runs itself with `jobs` threads; the other ranks ask for a run whenever a thread is free.
// Rank 0 merges sweep.csv once every rank has been told there is nothing left.
int RunMpi(const std::string& dir, const studies::SweepPlan& plan, const Shard& shard, int jobs, int threads, bool force,
           bool quiet, bool figures, const std::string& command_line) {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  struct Finalize {
    ~Finalize() { MPI_Finalize(); }
  } finalize;

  // Rank 0 prepares the folder; everyone learns whether that worked.
  std::string error;
  int input_error = 1;  // the kind of `error`: bad input (exit 2) or another failure (exit 1)
  SweepLocks locks;  // held by rank 0, the one that writes the folder
  if (rank == 0) {
    try {
      locks = LockSweep(dir, shard);
      studies::PrepareSweepDirectory(dir, plan, force);
    } catch (const InputError& e) {
      error = e.what();
    } catch (const std::exception& e) {  // a full disk (formats::WriteError): exit 1 on every rank
      error = e.what();
      input_error = 0;
    }
  }
  int len = static_cast<int>(error.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Bcast(&input_error, 1, MPI_INT, 0, MPI_COMM_WORLD);
  error.resize(static_cast<std::size_t>(len));
  MPI_Bcast(error.data(), len, MPI_CHAR, 0, MPI_COMM_WORLD);
  if (len > 0 && input_error) throw InputError(error);
  if (len > 0) throw std::runtime_error(error);

  std::mutex print;
  int finished = 0, failed = 0;
  const std::string who = " rank " + std::to_string(rank);
  if (rank == 0) {
    int already = 0;
    const std::vector<studies::SweepRun> todo = studies::PendingRuns(dir, plan, shard.index, shard.count, &already);
    if (!quiet)
      std::fprintf(stderr, "sweep %s: %zu runs, %d already done, %zu to run on %d ranks (%d jobs x %d threads each)\n",
                   plan.spec.name.c_str(), plan.runs.size(), already, todo.size(), size, jobs, threads);
    std::mutex queue;
    std::size_t next = 0;
    auto take = [&]() -> int {
      const std::lock_guard<std::mutex> lock(queue);
      return next < todo.size() ? static_cast<int>(next++) : -1;
    };
    std::atomic<int> local_failed{0};
    auto worker = [&] {
      for (int k; (k = take()) >= 0;)
        if (!RunOne(dir, plan, todo[static_cast<std::size_t>(k)], threads, quiet, print, &finished,
                    static_cast<int>(todo.size()), who))
          ++local_failed;
    };
    std::vector<std::thread> pool;
    for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
    // Dispatcher: answer until every thread of every other rank has been told "none left".
    std::vector<int> threads_of(static_cast<std::size_t>(size), -1), stopped(static_cast<std::size_t>(size), 0);
    auto all_stopped = [&] {
      for (int r = 1; r < size; ++r)
        if (threads_of[static_cast<std::size_t>(r)] < 0 || stopped[static_cast<std::size_t>(r)] < threads_of[static_cast<std::size_t>(r)])
          return false;
      return true;
    };
    while (!all_stopped()) {
      int asking = 0;
      MPI_Request req;
      MPI_Status st;
      MPI_Irecv(&asking, 1, MPI_INT, MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &req);
      int flag = 0;
      while (!flag) {
        MPI_Test(&req, &flag, &st);
        if (!flag) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      const int k = take();
      const int index = k >= 0 ? todo[static_cast<std::size_t>(k)].index : -1;
      const auto src = static_cast<std::size_t>(st.MPI_SOURCE);
      threads_of[src] = asking;
      if (index < 0) ++stopped[src];
      MPI_Request sreq;
      MPI_Isend(&index, 1, MPI_INT, st.MPI_SOURCE, kTagTask, MPI_COMM_WORLD, &sreq);
      Wait(&sreq);
    }
    for (auto& t : pool) t.join();
    failed = local_failed;
  } else {
    const int my_threads = provided >= MPI_THREAD_SERIALIZED ? jobs : 1;
    std::mutex mpi;
    std::atomic<int> local_failed{0};
    auto ask = [&]() -> int {
      const std::lock_guard<std::mutex> lock(mpi);
      int index = -1;
      MPI_Request req;
      MPI_Isend(&my_threads, 1, MPI_INT, 0, kTagRequest, MPI_COMM_WORLD, &req);
      Wait(&req);
      MPI_Irecv(&index, 1, MPI_INT, 0, kTagTask, MPI_COMM_WORLD, &req);
      Wait(&req);
      return index;
    };
    auto worker = [&] {
      for (int index; (index = ask()) >= 0;)
        if (!RunOne(dir, plan, plan.runs[static_cast<std::size_t>(index)], threads, quiet, print, &finished, 0, who))
          ++local_failed;
    };
    std::vector<std::thread> pool;
    for (int j = 1; j < my_threads; ++j) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    failed = local_failed;
  }
  int total_failed = 0;
  MPI_Reduce(&failed, &total_failed, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
  if (rank != 0) return failed ? 1 : 0;
  const int done = studies::MergeSweep(dir, figures, command_line);
  if (!quiet)
    std::printf("sweep %s: %d of %zu runs done on %d ranks%s; %s/sweep.csv\n", plan.spec.name.c_str(), done,
                plan.runs.size(), size,
                total_failed ? (", " + std::to_string(total_failed) + " failed (see --status)").c_str() : "", dir.c_str());
  return total_failed ? 1 : 0;
}

#endif

}  // namespace

int RunSweep(const Args& args) {
  po::options_description options("options");
  std::string sweep_path, out_dir, shard_text, status_dir, merge_dir;
  int jobs = 1, threads = 1, shards = 1, seeds = 0;
  std::vector<std::string> overrides;
  options.add_options()
      ("sweep", po::value(&sweep_path), "sweep file (YAML, docs/sweeps.md)")
      ("out", po::value(&out_dir), "output folder (plan.json, runs/, sweep.csv, summary.csv, figures, report.html)")
      ("jobs", po::value(&jobs)->default_value(jobs), "runs executed at the same time (per process or MPI rank)")
      ("threads", po::value(&threads)->default_value(threads),
       "worker threads of each run (results do not depend on it); a process uses up to jobs x threads cores")
      ("shard", po::value(&shard_text), "run only shard i of N (0-based, i/N): the runs whose index % N == i")
      ("seeds", po::value(&seeds), "replicate seeds per point: the scenario's seed + 0..N-1, instead of the sweep file's seeds")
      ("force", "run into a folder that holds a different (changed) sweep: runs whose inputs changed are redone")
      ("status", po::value(&status_dir), "say what is done, failed and pending in this sweep folder, then exit")
      ("shards", po::value(&shards)->default_value(shards), "with --status: also count per shard of N")
      ("merge", po::value(&merge_dir), "rebuild sweep.csv, summary.csv and the figures of this folder from its done runs")
      ("no-figures", "do not draw sweep-cost.png / sweep-ratio.png")
      ("quiet", "no progress output");
  AddSetOption(options, &overrides);
  po::positional_options_description positional;
  positional.add("sweep", 1);
  po::variables_map vm;
  if (!ParseCommandLine("sweep", "SWEEP.yaml --out DIR [--jobs K] [--threads N] [--shard i/N] [--set KEY.PATH=VALUE ...]\n"
                                 "       wcs sweep --status DIR [--shards N]\n       wcs sweep --merge DIR",
                        args, options, positional, vm))
    return 0;
  WCS_REQUIRE(jobs >= 1 && jobs <= 1024, "--jobs must be in [1, 1024], got " << jobs);
  WCS_REQUIRE(threads >= 1 && threads <= 1024, "--threads must be in [1, 1024], got " << threads);
  WCS_REQUIRE(shards >= 1 && shards <= 100000, "--shards must be in [1, 100000], got " << shards);
  const bool figures = vm.count("no-figures") == 0, quiet = vm.count("quiet") > 0;
  if (vm.count("status")) {
    std::cout << studies::SweepStatus(status_dir, shards);
    return 0;
  }
  if (vm.count("merge")) {
    const int done = studies::MergeSweep(merge_dir, figures, CommandLine("sweep", args));
    std::printf("merged %d done runs into %s/sweep.csv\n", done, merge_dir.c_str());
    return 0;
  }
  WCS_REQUIRE(vm.count("sweep"), "expected a sweep file (see: wcs sweep --help)");
  WCS_REQUIRE(vm.count("out"), "--out DIR is required to run a sweep (see: wcs sweep --help)");
  const Shard shard = vm.count("shard") ? ParseShard(shard_text) : Shard{};
  formats::CheckOutputDirectory(out_dir);
  WCS_REQUIRE(!vm.count("seeds") || (seeds >= 1 && seeds <= 100000), "--seeds must be in [1, 100000], got " << seeds);
  studies::SweepSpec spec = studies::LoadSweep(sweep_path, overrides);
  if (vm.count("seeds")) {
    spec.seeds.clear();
    spec.seed_count = seeds;
  }
  const studies::SweepPlan plan = studies::PlanSweep(spec);
#ifdef WCS_HAVE_MPI
  if (UnderMpirun()) return RunMpi(out_dir, plan, shard, jobs, threads, vm.count("force") > 0, quiet, figures, CommandLine("sweep", args));
#endif
  return RunLocal(out_dir, plan, shard, jobs, threads, vm.count("force") > 0, quiet, figures, CommandLine("sweep", args));
}

}  // namespace wcs::app

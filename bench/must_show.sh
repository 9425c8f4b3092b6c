#!/bin/bash
# Reruns every must-show measurement of docs/performance.md on this machine and leaves the raw
# outputs in OUT_DIR: the `wcs bench` table (float64, and the training rows in float32), three
# wcs-against-PyTorch/numpy comparisons (two float64, one float32), the CVODE-against-linearised
# Google Benchmark rows, and two timed runs of `wcs reproduce paper-noisy` (paper preset and
# tuned learner) in each precision with their peak memory. About 5 minutes on 2 idle cores.
#   bash bench/must_show.sh [BUILD_DIR] [OUT_DIR]       (defaults: build, runs/must-show)
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
out=${2:-$root/runs/must-show}
mkdir -p "$out"
cd "$root"
echo "start $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg)" > "$out/log"
"$build/wcs" bench --threads 2 --csv "$out/bench-table.csv" > "$out/bench-table.txt" 2>&1
"$build/wcs" bench --threads 2 --precision float32 --only "train-iteration paper-noisy m=10" > "$out/bench-f32.txt" 2>&1
for r in 1 2; do bash bench/peer/compare.sh "$build" 2 > "$out/compare-f64-$r.txt" 2>&1; done
bash bench/peer/compare.sh "$build" 2 float32 > "$out/compare-f32.txt" 2>&1
if [ -x "$build/bench/wcs_benchmarks" ]; then
  "$build/bench/wcs_benchmarks" --benchmark_filter='EnvStep(Linearised|NonlinearAdams|Nonlinear)/(128|300)/10' > "$out/cvode.txt" 2>&1
fi
for r in 1 2; do
  for p in float64 float32; do
    /usr/bin/time -f "%e s wall %M KB" -o "$out/paper-$p-$r.time" "$build/wcs" reproduce paper-noisy --preset paper \
      --precision $p --out "$out/paper-$p" --force > "$out/paper-$p-$r.log" 2>&1
    /usr/bin/time -f "%e s wall %M KB" -o "$out/tuned-$p-$r.time" "$build/wcs" reproduce paper-noisy \
      --precision $p --out "$out/tuned-$p" --force > "$out/tuned-$p-$r.log" 2>&1
  done
done
echo "end $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/log"
for f in "$out"/compare-*.txt; do echo "== $f"; tail -6 "$f"; done
for f in "$out"/*.time; do echo "$(basename "$f" .time): $(cat "$f")"; done

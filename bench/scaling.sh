#!/bin/bash
# Cost per iteration against the number of plants m (docs/performance.md, docs/figures/scaling.png):
# simulation alone (300 episodes x 10 steps, one thread) and one REINFORCE iteration (300 x 10,
# THREADS threads), from `wcs bench`, plotted log-log with a line of slope 1 (linear cost).
#   bash bench/scaling.sh [BUILD_DIR] [THREADS] [OUT_DIR]     (defaults: build, 2, docs/figures)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
threads=${2:-2}
out=${3:-$root/docs/figures}
mkdir -p "$out"
# FROM_CSV=file: plot the rows of an earlier `wcs bench --csv file` instead of measuring again.
if [ -n "${FROM_CSV:-}" ]; then
  { head -1 "$FROM_CSV"; grep "^simulate m=" "$FROM_CSV"; } > "$out/scaling-simulate.csv"
  grep "^train-iteration" "$FROM_CSV" > "$out/scaling-train.csv"
else
  "$build/wcs" bench --threads "$threads" --only "simulate m=" --csv "$out/scaling-simulate.csv" >/dev/null
  "$build/wcs" bench --threads "$threads" --only "train-iteration" --csv "$out/scaling-train.csv" >/dev/null
fi
grep "T=10" "$out/scaling-train.csv" > "$out/scaling-train-T10.csv" || true
command -v gnuplot >/dev/null || { echo "scaling.sh: gnuplot not found; the data are in $out/scaling-*.csv"; exit 0; }
gnuplot <<GP
set terminal pngcairo size 800,520 font ",11"
set output "$out/scaling.png"
set datafile separator ","
set logscale xy
set key top left
set grid
set xlabel "plants m"
set ylabel "seconds per iteration (300 episodes x 10 steps)"
set title "cost per iteration against m ($(nproc) cores)"
set xrange [8:1300]
stats "$out/scaling-simulate.csv" every ::1::1 using 3 nooutput
s10 = STATS_min
plot "$out/scaling-simulate.csv" using 2:3 every ::1 with linespoints pt 7 title "simulation (1 thread)", \
     "$out/scaling-train-T10.csv" using 2:3 with linespoints pt 5 title "training iteration ($threads threads)", \
     [10:1000] s10 * x / 10 with lines dt 2 lc rgb "gray" title "slope 1 from the simulation at m = 10"
GP
echo "wrote $out/scaling.png"

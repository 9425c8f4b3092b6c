#!/bin/bash
# The baseline evaluation as whole processes, side by side: `wcs simulate` of two baselines on
# paper-noisy (20 000 episodes x 40 steps, common random numbers, bootstrap intervals included)
# against the numpy peer's same evaluation (bench/peer/peer.py --whole: interpreter start, numpy
# import, draws shared by the policies, no intervals), REPEATS interleaved rounds, wall seconds
# and the ratio numpy / wcs per round. Prints the CPU, the kernels' target and the load.
#   bash bench/baseline_whole.sh [BUILD_DIR] [REPEATS] [POLICIES]
#   (defaults: build, 3, control-aware,myopic-optimal; WCS_SIMD_TARGET=avx2 forces the AVX2 kernels)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
repeats=${2:-3}
policies=${3:-control-aware,myopic-optimal}
wcs=$build/wcs
cd "$root"
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; kernels: $("$wcs" bench --only peak 2>&1 | sed -n 's/^kernels: target \([a-z0-9]*\).*/\1/p'); load: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "policies: $policies; 20000 episodes x 40 steps"
now() { date +%s.%N; }
for r in $(seq "$repeats"); do
  t0=$(now)
  "$wcs" simulate scenarios/paper-noisy.yaml --policy "$policies" --episodes 20000 --seed 1 --threads 2 > /dev/null
  t1=$(now)
  OMP_NUM_THREADS=2 /usr/bin/python3 bench/peer/peer.py --whole "$policies" --episodes 20000 --horizon 40 > /dev/null
  t2=$(now)
  /usr/bin/python3 -c "w=$t1-$t0; n=$t2-$t1; print(f'round $r: wcs {w:.3f} s, numpy {n:.3f} s, numpy / wcs {n / w:.1f}')"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"

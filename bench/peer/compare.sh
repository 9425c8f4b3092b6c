#!/bin/bash
# Runs wcs and its PyTorch / numpy peer (bench/peer/peer.py) on the same machine, one after the
# other, with the same thread count, and prints the throughput ratios wcs / peer.
#   bash bench/peer/compare.sh [BUILD_DIR] [THREADS] [DTYPE]   (defaults: build, 2, float64)
# DTYPE (float64 or float32) is the network's arithmetic on both sides (wcs --precision, torch
# --dtype: the whole torch script then runs in that type; wcs keeps its simulator in double).
# Needs Debian's python3-torch and python3-numpy (installed with apt-get if missing and possible).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${1:-$root/build}
threads=${2:-2}
dtype=${3:-float64}
[[ $dtype == float64 || $dtype == float32 ]] || { echo "compare.sh: DTYPE must be float64 or float32, got '$dtype'" >&2; exit 2; }
py=/usr/bin/python3
wcs=$build/wcs
[ -x "$wcs" ] || { echo "compare.sh: $wcs not found; build first (cmake --build $build)" >&2; exit 2; }
if ! $py -c "import torch, numpy" 2>/dev/null; then
  echo "compare.sh: python3-torch / python3-numpy missing; trying apt-get install" >&2
  if [ "$(id -u)" = 0 ]; then apt-get install -y python3-torch python3-numpy >&2
  else sudo -n apt-get install -y python3-torch python3-numpy >&2 || {
    echo "compare.sh: cannot install; run: sudo apt-get install python3-torch python3-numpy" >&2; exit 2; }
  fi
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; network $dtype; load: $(cut -d' ' -f1-3 /proc/loadavg)"
"$wcs" bench --threads "$threads" --precision "$dtype" --csv "$tmp/wcs.csv" --only "paper-noisy m=10 N" >/dev/null 2>&1
"$wcs" bench --threads "$threads" --precision "$dtype" --csv "$tmp/wcs-base.csv" --only "evaluate paper-noisy" >/dev/null 2>&1
$py "$here/peer.py" --threads "$threads" --dtype "$dtype" > "$tmp/peer.csv"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
$py - "$tmp/wcs.csv" "$tmp/wcs-base.csv" "$tmp/peer.csv" <<'PY'
import csv, sys
wcs = {}
for f in sys.argv[1:3]:
    for r in csv.DictReader(open(f)):
        wcs[r["workload"]] = float(r["sample_steps_per_s"])
peer = {}
for line in open(sys.argv[3]):
    name, s, n = line.strip().split(",")
    peer[name] = float(n) / float(s)
pairs = [
    ("training iteration T=10", "train-iteration paper-noisy m=10 N=300 T=10", "torch train-iteration N=300 T=10"),
    ("training iteration T=40", "train-iteration paper-noisy m=10 N=300 T=40", "torch train-iteration N=300 T=40"),
    ("evaluation, four policies", "evaluate paper-noisy 2000x40 four policies", "torch evaluate 2000x40 four policies"),
    ("evaluation, baselines vs torch", "evaluate paper-noisy 2000x40 baselines", "torch evaluate 2000x40 baselines"),
    ("evaluation, baselines vs numpy", "evaluate paper-noisy 2000x40 baselines", "numpy evaluate 2000x40 baselines"),
]
print(f"{'workload':34s} {'wcs sample-steps/s':>20s} {'peer sample-steps/s':>20s} {'wcs/peer':>9s}")
for label, w, p in pairs:
    if w in wcs and p in peer:
        print(f"{label:34s} {wcs[w]:20.4g} {peer[p]:20.4g} {wcs[w] / peer[p]:9.1f}")
PY

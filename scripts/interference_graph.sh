#!/usr/bin/env bash
# Does the interference graph help the deep-set policy? (docs/training.md, "The interference graph")
#   scripts/interference_graph.sh OUTDIR [SEEDS] [TEST_EPISODES] [SCENARIO]
# For every training seed in SEEDS (default "1 2 3") trains the default learner with the deep-set
# architecture twice on SCENARIO (default scenarios/interference.yaml): with the mean pool only
# (`deep-set`) and with the interference-graph pool as well (`graph`), evaluates both on the same
# test episodes (common random numbers) beside equal and control-aware, and prints a Markdown
# table of paired ratios with 95% intervals (scripts/paired_ratio.py).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/interference_graph.sh OUTDIR [SEEDS] [TEST_EPISODES] [SCENARIO]}
seeds=${2:-1 2 3}
episodes=${3:-20000}
scen=${4:-scenarios/interference.yaml}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
wcs=build/wcs
mkdir -p "$out"
ratio() { "$py" scripts/paired_ratio.py "$1" "$2" | sed -n 's/^A \/ B = //p' | sed 's/ (95%, delta method)//'; }
echo "| seed | train s (deep-set, graph) | graph / deep-set | graph / control-aware | deep-set / control-aware |"
echo "|---|---|---|---|---|"
for seed in $seeds; do
  times=()
  for run in deep-set graph; do
    extra=()
    [[ $run == graph ]] && extra=(--set learner.policy.graph=interference)
    start=$SECONDS
    $wcs train "$scen" --architecture deep-set "${extra[@]}" --seed "$seed" --threads 1 --quiet --no-figures --force \
      --out "$out/s$seed-$run-train" >/dev/null
    times+=("$((SECONDS - start))")
    $wcs evaluate "$scen" --policy-file "$out/s$seed-$run-train/policy.json" --policy control-aware,equal \
      --episodes "$episodes" --quiet --no-figures --force --out "$out/s$seed-$run-eval" >/dev/null
  done
  g=$out/s$seed-graph-eval/eval.csv d=$out/s$seed-deep-set-eval/eval.csv
  echo "| $seed | ${times[0]}, ${times[1]} | $(ratio "$g" "$d") | $(ratio "$g" "$g:control-aware") | $(ratio "$d" "$d:control-aware") |"
done

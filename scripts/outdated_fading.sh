#!/usr/bin/env bash
# Does a learned policy gain from correlated fading when it sees the fading one step late?
# (docs/channel-models.md, "Outdated fading observations")
#   scripts/outdated_fading.sh OUTDIR [SEEDS] [TEST_EPISODES]
# On scenarios/outdated-fading.yaml (Gauss-Markov fading, rho = 0.9, the fading observed one
# sample period late with noise variance 0.4), for every training seed in SEEDS (default
# "1 2 3 4 5"), trains the scenario's learner twice:
#   late-0.9  on rho = 0.9 (the scenario itself: the late observation predicts the fading)
#   late-0    on rho = 0 (i.i.d. fading: the late observation carries nothing)
# and evaluates both on the same rho = 0.9 test episodes (common random numbers), with
# myopic-optimal and control-aware beside them. Then the model-based rules alone on rho = 0 and
# on rho = 0.9 with the current fading (observation.fading_delay = 0). Prints Markdown tables of
# paired ratios with 95% intervals (scripts/paired_ratio.py). One training (the scenario's per-plant
# network) takes about 85 s on one core of a 2-core machine; the whole run with 5 seeds about
# 20 minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/outdated_fading.sh OUTDIR [SEEDS] [TEST_EPISODES]}
seeds=${2:-1 2 3 4 5}
episodes=${3:-20000}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
wcs=build/wcs
scen=scenarios/outdated-fading.yaml
mkdir -p "$out"
ratio() { "$py" scripts/paired_ratio.py "$1" "$2" | sed -n 's/^A \/ B = //p' | sed 's/ (95%, delta method)//'; }

echo "| seed | train s (late-0.9, late-0) | late-0.9 / late-0 | late-0.9 / myopic-optimal | late-0.9 / control-aware | late-0 / control-aware |"
echo "|---|---|---|---|---|---|"
for seed in $seeds; do
  times=()
  for rho in 0.9 0; do
    dir=$out/s$seed-late-$rho
    start=$SECONDS
    $wcs train $scen --set channel.fading.correlation=$rho --seed "$seed" --threads 1 --quiet --no-figures --force \
      --out "$dir-train" >/dev/null
    times+=("$((SECONDS - start))")
    $wcs evaluate $scen --policy-file "$dir-train/policy.json" --allow-other-scenario \
      --policy myopic-optimal,control-aware --episodes "$episodes" --quiet --no-figures --force --out "$dir-eval" >/dev/null
  done
  a=$out/s$seed-late-0.9-eval/eval.csv
  b=$out/s$seed-late-0-eval/eval.csv
  echo "| $seed | ${times[0]}, ${times[1]} | $(ratio "$a" "$b") | $(ratio "$a" "$a:myopic-optimal") | $(ratio "$a" "$a:control-aware") | $(ratio "$b" "$b:control-aware") |"
done
# The model-based rules: on i.i.d. fading (rho = 0, the late observation is noise) and on
# rho = 0.9 with the current fading observed (no delay), for comparison.
$wcs evaluate $scen --set channel.fading.correlation=0 --policy myopic-optimal,control-aware --episodes "$episodes" \
  --quiet --no-figures --force --out "$out/baselines-rho0" >/dev/null
$wcs evaluate $scen --set observation.fading_delay=0 --policy myopic-optimal,control-aware --episodes "$episodes" \
  --quiet --no-figures --force --out "$out/baselines-current" >/dev/null
first=$out/s${seeds%% *}-late-0.9-eval/eval.csv
echo
echo "| fading | observed | myopic-optimal / control-aware |"
echo "|---|---|---|"
echo "| rho = 0.9 | one step late | $(ratio "$first:myopic-optimal" "$first:control-aware") |"
echo "| rho = 0 | one step late | $(ratio "$out/baselines-rho0/eval.csv:myopic-optimal" "$out/baselines-rho0/eval.csv:control-aware") |"
echo "| rho = 0.9 | current | $(ratio "$out/baselines-current/eval.csv:myopic-optimal" "$out/baselines-current/eval.csv:control-aware") |"

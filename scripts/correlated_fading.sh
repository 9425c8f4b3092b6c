#!/usr/bin/env bash
# Does a learned policy gain from correlated fading? (docs/channel-models.md, "Fading memory")
#   scripts/correlated_fading.sh OUTDIR [SEEDS] [TEST_EPISODES]
# On scenarios/gauss-markov-memory.yaml (Gauss-Markov fading, rho = 0.9, fading observations
# with noise variance 1, fading memory K = 2), for every training seed in SEEDS (default
# "1 2 3 4 5"), trains the default learner three times:
#   memory-0.9  with memory, on rho = 0.9 (the scenario itself)
#   memory-0    with memory, on rho = 0 (i.i.d. fading: the earlier observations carry nothing)
#   plain-0.9   without memory (observation.fading_memory = 0), on rho = 0.9
# and evaluates all three on the same rho = 0.9 test episodes (common random numbers: memory
# draws no random number, so the episodes are the same with and without it), with
# myopic-optimal and control-aware beside them. Prints a Markdown table of paired ratios with
# 95% intervals (scripts/paired_ratio.py). One training takes about 45-60 s on one core of a
# 2-core machine; the whole run with 5 seeds about 15 minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/correlated_fading.sh OUTDIR [SEEDS] [TEST_EPISODES]}
seeds=${2:-1 2 3 4 5}
episodes=${3:-20000}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
wcs=build/wcs
scen=scenarios/gauss-markov-memory.yaml
mkdir -p "$out"

declare -A sets=(
  [memory-0.9]="--set channel.fading.correlation=0.9"
  [memory-0]="--set channel.fading.correlation=0"
  [plain-0.9]="--set observation.fading_memory=0"
)
ratio() { "$py" scripts/paired_ratio.py "$1" "$2" | sed -n 's/^A \/ B = //p' | sed 's/ (95%, delta method)//'; }

echo "| seed | train s (memory 0.9, memory 0, plain 0.9) | memory-0.9 / memory-0 | memory-0.9 / plain-0.9 | memory-0.9 / myopic-optimal | memory-0.9 / control-aware |"
echo "|---|---|---|---|---|---|"
for seed in $seeds; do
  times=()
  for run in memory-0.9 memory-0 plain-0.9; do
    dir=$out/s$seed-$run
    start=$SECONDS
    # shellcheck disable=SC2086
    $wcs train $scen ${sets[$run]} --seed "$seed" --threads 1 --quiet --no-figures --force --out "$dir-train" >/dev/null
    times+=("$((SECONDS - start))")
    eval_set=""
    [[ $run == plain-0.9 ]] && eval_set="--set observation.fading_memory=0"
    # shellcheck disable=SC2086
    $wcs evaluate $scen $eval_set --policy-file "$dir-train/policy.json" --allow-other-scenario \
      --policy myopic-optimal,control-aware --episodes "$episodes" --quiet --no-figures --force --out "$dir-eval" >/dev/null
  done
  a=$out/s$seed-memory-0.9-eval/eval.csv
  echo "| $seed | ${times[0]}, ${times[1]}, ${times[2]} | $(ratio "$a" "$out/s$seed-memory-0-eval/eval.csv") | $(ratio "$a" "$out/s$seed-plain-0.9-eval/eval.csv") | $(ratio "$a" "$a:myopic-optimal") | $(ratio "$a" "$a:control-aware") |"
done
# The model-based rules on i.i.d. fading (the same scenario with rho = 0), for comparison.
$wcs evaluate $scen --set channel.fading.correlation=0 --policy myopic-optimal,control-aware --episodes "$episodes" \
  --quiet --no-figures --force --out "$out/baselines-rho0" >/dev/null
echo
echo "rho = 0.9: myopic-optimal / control-aware = $(ratio "$out/s${seeds%% *}-memory-0.9-eval/eval.csv:myopic-optimal" "$out/s${seeds%% *}-memory-0.9-eval/eval.csv:control-aware")"
echo "rho = 0:   myopic-optimal / control-aware = $(ratio "$out/baselines-rho0/eval.csv:myopic-optimal" "$out/baselines-rho0/eval.csv:control-aware")"

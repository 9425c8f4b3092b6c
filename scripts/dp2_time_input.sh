#!/usr/bin/env bash
# dp2 with and without the time input (docs/optimality.md, "Stationary policies and the time
# input"): trains scenarios/dp2.yaml with its learner section as it was when that table was
# measured (the time input on; `log_fading`, `initial_scale` and `exploration_std` set back to
# what they were before the log-fading feature, see $before below) and with
# `--set learner.policy.time_input=false` too (a stationary policy), each on one thread, for
# every seed, and evaluates both
# against the exact optimum (the DP policy of `wcs dp`) on the same test episodes (evaluation
# seed 1, common random numbers). Prints a Markdown table of the paired ratios learned / dp and
# time-input / stationary with their 95% intervals (scripts/paired_ratio.py), and the training
# wall times.
#   scripts/dp2_time_input.sh OUTDIR [SEEDS] [TEST_EPISODES]
# SEEDS defaults to "1 2 3 4 5", TEST_EPISODES to 200000.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/dp2_time_input.sh OUTDIR [SEEDS] [TEST_EPISODES]}
seeds=${2:-1 2 3 4 5}
episodes=${3:-200000}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
mkdir -p "$out"
# dp2's learner section before the log-fading feature (docs/optimality.md, "The log-fading
# feature"), which this table predates.
before=(--set learner.policy.log_fading=false --set 'learner.initial_scale=[0.5, 20]'
        --set 'learner.exploration_std=[2.0, 0.1]')
if [[ ! -f $out/dp/dp-table.txt ]]; then
  echo "dp2_time_input: the DP optimum (wcs dp)" >&2
  build/wcs dp scenarios/dp2.yaml --threads 2 --no-error-bound --force --out "$out/dp" > "$out/dp.log"
fi
if [[ ! -f $out/dp-eval/eval.csv ]]; then
  build/wcs evaluate scenarios/dp2.yaml --policy "dp:$out/dp/dp-table.txt,myopic-optimal" \
    --episodes "$episodes" --resamples 200 --threads 2 --force --out "$out/dp-eval" > /dev/null
fi
ratio() {  # A B: "r [lo, hi]" of the paired ratio of means
  "$py" scripts/paired_ratio.py "$1" "$2" | sed -n 's/^A \/ B = \([^ ]*\) \(\[[^]]*\]\).*/\1 \2/p'
}
echo "| seed | stationary / dp | train s | time input / dp | train s | time input / stationary |"
echo "|---|---|---|---|---|---|"
for s in $seeds; do
  row="| $s |"
  for v in stationary time; do
    flags=("${before[@]}")
    [[ $v == stationary ]] && flags+=(--set learner.policy.time_input=false)
    d=$out/$v-$s
    if [[ ! -f $d/policy.json ]]; then
      t0=$(date +%s.%N)
      build/wcs train scenarios/dp2.yaml "${flags[@]}" --seed "$s" --threads 1 --force --out "$d" > "$d.log" 2>&1
      t1=$(date +%s.%N)
      "$py" -c "print(round($t1 - $t0, 1))" > "$d.seconds"
    fi
    if [[ ! -f $d-eval/eval.csv ]]; then
      build/wcs evaluate scenarios/dp2.yaml --policy-file "$d/policy.json" --policy myopic-optimal \
        --episodes "$episodes" --resamples 200 --threads 2 --force --out "$d-eval" > /dev/null
    fi
    row="$row $(ratio "$d-eval/eval.csv:learned" "$out/dp-eval/eval.csv:dp") | $(cat "$d.seconds") |"
  done
  row="$row $(ratio "$out/time-$s-eval/eval.csv:learned" "$out/stationary-$s-eval/eval.csv:learned") |"
  echo "$row"
done

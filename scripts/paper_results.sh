#!/usr/bin/env bash
# The results tables of docs/reproducing-the-paper.md: trains each learner configuration on the
# paper's two experiments for several training seeds, evaluates every trained policy with the
# baselines on the same test episodes (common random numbers), and prints Markdown tables with
# paired 95% intervals (percentile bootstrap, docs/statistics.md) of the ratio of means against
# the control-aware heuristic and against myopic-optimal.
#   scripts/paper_results.sh OUTDIR [SEEDS] [TEST_EPISODES] [THREADS] [CONFIGS]
# SEEDS is a list such as "1 2 3 4 5" (default); TEST_EPISODES (default 100000) are the episodes
# of the paired comparison, drawn from the scenario's test seed; CONFIGS a list of indices into
# `configs` below (default: all). A run whose OUTDIR/I-seedS/train/policy.json exists is not
# trained again. Needs build/wcs and Debian's python3. About 2-3 minutes per seed on a 2-core
# machine.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/paper_results.sh OUTDIR [SEEDS] [TEST_EPISODES] [THREADS] [CONFIGS]}
seeds=${2:-1 2 3 4 5}
episodes=${3:-100000}
threads=${4:-2}
only=${5:-}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
mkdir -p "$out"

# paper-clean's learner section before the water-fill head (the softmax head, linear state
# features, log-cost returns, exploration std 2.0 -> 0.1).
softmax="--set learner.policy.head=gaussian-softmax --set learner.policy.log_state=false --set learner.returns=log-cost --set learner.exploration_std=[2.0,0.1]"
# experiment | label | train flags
configs=(
  "paper-noisy|per-plant 2 x 32, paired baseline (default)|"
  "paper-noisy|per-plant 2 x 32, batch baseline (earlier default)|--set learner.baseline=batch"
  "paper-noisy|central 2 x 64|--architecture central --hidden 64,64 --set learner.baseline=batch"
  "paper-noisy|per-plant 2 x 32, 750 iterations|--architecture per-plant --hidden 32,32 --iterations 750 --set learner.baseline=batch"
  "paper-clean|per-plant 2 x 32, water-fill head (default)|"
  "paper-clean|per-plant 2 x 32, softmax head (earlier default)|$softmax"
  "paper-clean|central 2 x 64, softmax head|--architecture central --hidden 64,64 $softmax"
)

rows=()
for i in "${!configs[@]}"; do
  if [[ -n $only && " $only " != *" $i "* ]]; then continue; fi
  IFS='|' read -r experiment label flags <<<"${configs[$i]}"
  for seed in $seeds; do
    dir="$out/$i-seed$seed"
    echo "paper_results [$i] $experiment, $label, training seed $seed" >&2
    if [[ ! -f $dir/train/policy.json ]]; then
      # shellcheck disable=SC2086
      build/wcs train "scenarios/$experiment.yaml" $flags --seed "$seed" --threads "$threads" \
        --quiet --force --out "$dir/train" >/dev/null
    fi
    for ref in control-aware myopic-optimal; do
      build/wcs evaluate "scenarios/$experiment.yaml" --policy-file "$dir/train/policy.json" \
        --policy control-aware,myopic-optimal,equal --episodes "$episodes" --reference "$ref" \
        --threads "$threads" --json > "$dir/eval-$ref.json"
    done
    rows+=("$experiment|$label|$seed|$dir")
  done
done

"$py" - "$episodes" "${rows[@]}" <<'PY'
import json, sys
episodes = int(sys.argv[1])
def load(d, ref):
    ev = json.load(open(f"{d}/eval-{ref}.json"))
    return {p["policy"]: p for p in ev["policies"]}
def ci(p):
    r, (lo, hi) = p["paired"]["ratio"], p["paired"]["ratio_ci"]
    return f"{r:.3f} [{lo:.3f}, {hi:.3f}]"
current = None
for row in sys.argv[2:]:
    experiment, label, seed, d = row.split("|")
    ca, mo = load(d, "control-aware"), load(d, "myopic-optimal")
    if experiment != current:
        current = experiment
        print(f"\n**{experiment}**, {episodes} paired test episodes: `myopic-optimal` / heuristic "
              f"{ci(ca['myopic-optimal'])}, `equal` / heuristic {ci(ca['equal'])}, heuristic mean "
              f"{ca['control-aware']['mean']:.1f} [{ca['control-aware']['mean_ci'][0]:.1f}, "
              f"{ca['control-aware']['mean_ci'][1]:.1f}]\n")
        print("| learned policy | training seed | mean [95% CI] | learned / heuristic [95% CI] | "
              "learned / myopic-optimal [95% CI] | wins vs heuristic | wins vs myopic-optimal |")
        print("|---|---|---|---|---|---|---|")
    l, lm = ca["learned"], mo["learned"]
    print(f"| {label} | {seed} | {l['mean']:.1f} [{l['mean_ci'][0]:.1f}, {l['mean_ci'][1]:.1f}] | "
          f"{ci(l)} | {ci(lm)} | {l['paired']['win_rate'] * 100:.1f}% | "
          f"{lm['paired']['win_rate'] * 100:.1f}% |")
PY

#!/usr/bin/env bash
# Ablation of the learner's choices on one of the paper's experiments: trains one policy per
# configuration (same training seed) and evaluates each on the same test episodes (common random
# numbers), then prints a Markdown table of test cost relative to the control-aware heuristic:
# the paired ratio of means with its 95% interval (percentile bootstrap, docs/statistics.md) for
# each training seed.
#   scripts/ablation.sh paper-noisy runs/ablation-noisy [SEEDS] [THREADS] [TEST_EPISODES]
# SEEDS is a list such as "1 2 3" (default "1"); TEST_EPISODES defaults to 20000. Needs build/wcs
# and python3 (for the table). Takes about 20-60 s per configuration and seed on a 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
experiment=${1:?usage: scripts/ablation.sh paper-clean|paper-noisy OUTDIR [SEED] [THREADS]}
out=${2:?usage: scripts/ablation.sh paper-clean|paper-noisy OUTDIR [SEED] [THREADS]}
seeds=${3:-1}
threads=${4:-2}
episodes=${5:-20000}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
base=scenarios/$experiment.yaml
mkdir -p "$out"

# name | preset | learner section overrides (YAML, one line per key)
configs=(
  "paper literal|paper|"
  "tuned|tuned|"
  "tuned, raw observations|tuned|  policy: {features: raw}"
  "tuned, cost returns (no log, no state-scale baseline)|tuned|  returns: cost\n  state_scale_baseline: false"
  "tuned, no state-scale baseline|tuned|  state_scale_baseline: false"
  "tuned, no pre-training|tuned|  pretrain_iterations: 0"
  "tuned, training horizon and initial states of the paper|tuned|  horizon: train\n  initial_scale: [1, 1]"
  "tuned, exploration std 0.5 to 0.1|tuned|  exploration_std: [0.5, 0.1]"
  "tuned, constant learning rate, no clipping|tuned|  learning_rate: [3.0e-4, 3.0e-4]\n  grad_clip: 0"
  "tuned, per-plant shared network (750 iterations)|tuned|  iterations: 750\n  policy: {architecture: per-plant, hidden: [32, 32]}"
)

rows=()
for i in "${!configs[@]}"; do
  IFS='|' read -r name preset extra <<<"${configs[$i]}"
  row="$name"
  for seed in $seeds; do
    dir="$out/$i-seed$seed"
    mkdir -p "$dir"
    # The base scenario's own learner: section (if any, always last) is replaced by the configuration's.
    { sed '/^learner:/,$d' "$base"; printf 'learner:\n'; [[ -n $extra ]] && printf "$extra\n" || printf '  {}\n'; } > "$dir/scenario-in.yaml"
    echo "ablation [$i] $name, training seed $seed" >&2
    if [[ ! -f $dir/train/policy.json ]]; then
      build/wcs train "$dir/scenario-in.yaml" --preset "$preset" --seed "$seed" --threads "$threads" --quiet --force --out "$dir/train"
    fi
    build/wcs evaluate "$dir/scenario-in.yaml" --policy-file "$dir/train/policy.json" --threads "$threads" --json \
      --policy equal,control-aware,myopic-optimal --reference control-aware --episodes "$episodes" > "$dir/eval.json"
    row+="|$dir/eval.json|$dir/train/timing.csv"
  done
  rows+=("$row")
done

"$py" - "$seeds" "$episodes" "${rows[@]}" <<'PY'
import json, sys
seeds, episodes = sys.argv[1].split(), int(sys.argv[2])
def ci(p):
    r, (lo, hi) = p["paired"]["ratio"], p["paired"]["ratio_ci"]
    return f"{r:.3f} [{lo:.3f}, {hi:.3f}]"
print(f"learned / heuristic: paired ratio of means [95% interval] on {episodes} test episodes, per training seed\n")
print("| configuration | " + " | ".join(f"seed {s}" for s in seeds) +
      " | wins vs heuristic (seed " + seeds[0] + ") | training time (s, seed " + seeds[0] + ") |")
print("|---|" + "---|" * len(seeds) + "---|---|")
myopic = None
for row in sys.argv[3:]:
    name, *paths = row.split("|")
    cells, first = [], None
    for path, timing in zip(paths[0::2], paths[1::2]):
        pol = {p["policy"]: p for p in json.load(open(path))["policies"]}
        cells.append(ci(pol["learned"]))
        if first is None:
            first = (pol["learned"]["paired"]["win_rate"],
                     sum(float(line.split(",")[1]) for line in open(timing).readlines()[1:]))
        myopic = ci(pol["myopic-optimal"])
    print(f"| {name} | " + " | ".join(cells) + f" | {first[0] * 100:.1f}% | {first[1]:.0f} |")
print(f"\nmyopic-optimal / heuristic on the same episodes: {myopic}")
PY

#!/usr/bin/env bash
# Ablation of the learner's choices on one of the paper's experiments: trains one policy per
# configuration (same training seed) and evaluates each on the same test episodes (common random
# numbers), then prints a Markdown table of test cost relative to the control-aware heuristic.
#   scripts/ablation.sh paper-noisy runs/ablation-noisy [SEED] [THREADS]
# Needs build/wcs and python3 (for the table). Takes about 1-2 minutes per configuration on a
# 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
experiment=${1:?usage: scripts/ablation.sh paper-clean|paper-noisy OUTDIR [SEED] [THREADS]}
out=${2:?usage: scripts/ablation.sh paper-clean|paper-noisy OUTDIR [SEED] [THREADS]}
seed=${3:-1}
threads=${4:-2}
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
  dir="$out/$i"
  mkdir -p "$dir"
  # The base scenario's own learner: section (if any, always last) is replaced by the configuration's.
  { sed '/^learner:/,$d' "$base"; printf 'learner:\n'; [[ -n $extra ]] && printf "$extra\n" || printf '  {}\n'; } > "$dir/scenario-in.yaml"
  echo "ablation [$i] $name" >&2
  build/wcs train "$dir/scenario-in.yaml" --preset "$preset" --seed "$seed" --threads "$threads" --quiet --force --out "$dir/train"
  build/wcs evaluate "$dir/scenario-in.yaml" --policy-file "$dir/train/policy.json" --threads "$threads" --json --force \
    --out "$dir/eval" > "$dir/eval.json"
  rows+=("$name|$dir/eval.json|$dir/train/timing.csv")
done

python3 - "${rows[@]}" <<'PY'
import json, sys
print("| configuration | learned / heuristic (mean) | learned / heuristic (median) | wins vs heuristic | myopic-optimal / heuristic | training time (s) |")
print("|---|---|---|---|---|---|")
for row in sys.argv[1:]:
    name, path, timing = row.split("|")
    ev = json.load(open(path))
    pol = {p["policy"]: p for p in ev["policies"]}
    l, h, m = pol["learned"], pol["control-aware"], pol["myopic-optimal"]
    secs = sum(float(line.split(",")[1]) for line in open(timing).readlines()[1:])
    print(f"| {name} | {l['mean'] / h['mean']:.3f} | {l['median'] / h['median']:.3f} | "
          f"{h['win_rate_of_learned'] * 100:.1f}% | {m['mean'] / h['mean']:.3f} | {secs:.0f} |")
PY

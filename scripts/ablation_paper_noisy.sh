#!/usr/bin/env bash
# The paper-noisy ablation of docs/training.md ("Ablation on paper-noisy"): REINFORCE,
# actor-critic and PPO, each with the central, per-plant and deep-set (with plant_growth)
# networks, trained on scenarios/paper-noisy.yaml at about equal wall time, and each evaluated
# against myopic-optimal on the same test episodes (common random numbers). Prints a Markdown
# table with each training seed's paired ratio learned / myopic-optimal and the measured wall
# time of every training.
#   scripts/ablation_paper_noisy.sh OUTDIR [SEEDS] [TEST_EPISODES]
# SEEDS defaults to "1 2", TEST_EPISODES to 100000. One thread per run. The iteration counts
# give every configuration about the wall time of the default (the scenario's learner:
# REINFORCE, per-plant network 2 x 32, 2000 iterations: 70.6 s), from timing runs of 30 and 90
# iterations of each configuration on one thread of the 2-core AMD EPYC of the docs (a fixed
# part, mostly pre-training, plus a time per iteration); about 18 minutes per seed.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/ablation_paper_noisy.sh OUTDIR [SEEDS] [TEST_EPISODES]}
seeds=${2:-1 2}
episodes=${3:-100000}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
mkdir -p "$out"
scen=scenarios/paper-noisy.yaml

# name | iterations | training flags over the scenario's learner (per-plant 2 x 32, REINFORCE),
# every one with the batch baseline the ablation was measured with (the scenario's learner now
# takes paired rollouts, which the learners with a critic refuse)
batch="--set learner.baseline=batch"
central="--architecture central --hidden 64,64"
growth="--architecture deep-set --set learner.policy.plant_growth=true"
ac="--set learner.algorithm=actor-critic"
ppo="--set learner.algorithm=ppo"
configs=(
  "REINFORCE, central 2 x 64|6407|$central"
  "REINFORCE, per-plant 2 x 32 (default)|2000|"
  "REINFORCE, deep-set 2 x 32 + growth|478|$growth"
  "actor-critic, central 2 x 64|1665|$ac $central"
  "actor-critic, per-plant 2 x 32|895|$ac"
  "actor-critic, deep-set 2 x 32 + growth|467|$ac $growth"
  "PPO, central 2 x 64|1000|$ppo $central"
  "PPO, per-plant 2 x 32|368|$ppo"
  "PPO, deep-set 2 x 32 + growth|140|$ppo $growth"
)

results=$out/results.txt
: > "$results"
for i in "${!configs[@]}"; do
  IFS='|' read -r name iterations flags <<<"${configs[$i]}"
  flags="$batch $flags"
  for seed in $seeds; do
    dir=$out/$i-seed$seed
    echo "ablation [$i] $name, training seed $seed" >&2
    start=$(date +%s.%N)
    # shellcheck disable=SC2086  # $flags is a list of arguments
    build/wcs train $scen --seed "$seed" --threads 1 --iterations "$iterations" $flags \
      --quiet --no-figures --force --out "$dir/train"
    end=$(date +%s.%N)
    build/wcs evaluate $scen --policy-file "$dir/train/policy.json" --policy myopic-optimal,control-aware \
      --reference myopic-optimal --episodes "$episodes" --threads 1 --json > "$dir/eval.json"
    echo "$i|$name|$iterations|$seed|$start|$end|$dir/eval.json" >> "$results"
  done
done

"$py" - "$results" <<'PY'
import collections
import json
import sys

rows = collections.OrderedDict()
for line in open(sys.argv[1]):
    i, name, iterations, seed, start, end, path = line.rstrip("\n").split("|")
    policies = {p["policy"]: p for p in json.load(open(path))["policies"]}  # evaluate --json
    learned, aware = policies["learned"]["paired"], policies["control-aware"]["paired"]
    r = rows.setdefault(name, {"iterations": iterations, "ratios": [], "cis": [], "walls": [], "aware": aware["ratio"]})
    r["ratios"].append(learned["ratio"])
    r["cis"].append(learned["ratio_ci"])
    r["walls"].append(float(end) - float(start))
print("| configuration | iterations | train wall (s), mean | learned / myopic-optimal, per seed [95% paired interval] | mean |")
print("|---|---|---|---|---|")
for name, r in rows.items():
    n = len(r["ratios"])
    per = "; ".join(f"{x:.3f} [{c[0]:.3f}, {c[1]:.3f}]" for x, c in zip(r["ratios"], r["cis"]))
    print(f"| {name} | {r['iterations']} | {sum(r['walls']) / n:.1f} | {per} | {sum(r['ratios']) / n:.3f} |")
some = next(iter(rows.values()))
print(f"\ncontrol-aware / myopic-optimal on the same episodes: {some['aware']:.3f}")
PY

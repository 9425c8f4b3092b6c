#!/usr/bin/env bash
# The dp2 ablation of docs/training.md ("Ablation on dp2"): REINFORCE, actor-critic and PPO, each
# with the central, per-plant and deep-set (with plant_growth) networks, trained on
# scenarios/dp2.yaml at about equal wall time, and each evaluated against the exact optimum (the
# DP policy of `wcs dp`) on the same test episodes. Prints a Markdown table with each training
# seed's paired ratio learned / dp, and the measured wall time of every training.
#   scripts/ablation_dp2.sh OUTDIR [SEEDS] [TEST_EPISODES]
# SEEDS defaults to "1 2 3 4 5", TEST_EPISODES to 100000. One thread per run. The iteration
# counts give every configuration about the wall time of the default (REINFORCE, central, 2000
# iterations: 18.5 s on the 2-core AMD EPYC of the docs); about 15 minutes for five seeds.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/ablation_dp2.sh OUTDIR [SEEDS] [TEST_EPISODES]}
seeds=${2:-1 2 3 4 5}
episodes=${3:-100000}
py=/usr/bin/python3
[[ -x $py ]] || py=python3
mkdir -p "$out"

# name | iterations | training flags (actor-critic and PPO refuse dp2's scaled-cost returns)
growth="--architecture deep-set --set learner.policy.plant_growth=true"
ac="--set learner.algorithm=actor-critic --set learner.returns=log-cost"
ppo="--set learner.algorithm=ppo --set learner.returns=log-cost"
# Every configuration is stationary (--set learner.policy.time_input=false) and runs with the
# rest of dp2's learner section as it was then: the table of docs/training.md was measured before
# dp2's learner section turned the time input, the log fading, the wider initial scale and the
# larger final exploration std on.
stationary="--set learner.policy.time_input=false --set learner.policy.log_fading=false --set learner.initial_scale=[0.5,20] --set learner.exploration_std=[2.0,0.1]"
configs=(
  "REINFORCE, central|2000|"
  "REINFORCE, per-plant|789|--architecture per-plant"
  "REINFORCE, deep-set + growth|159|$growth"
  "actor-critic, central|492|$ac"
  "actor-critic, per-plant|342|$ac --architecture per-plant"
  "actor-critic, deep-set + growth|94|$ac $growth"
  "PPO, central|267|$ppo"
  "PPO, per-plant|167|$ppo --architecture per-plant"
  "PPO, deep-set + growth|37|$ppo $growth"
)

if [[ ! -f $out/dp/dp-table.txt ]]; then
  echo "ablation: the DP optimum (wcs dp)" >&2
  build/wcs dp scenarios/dp2.yaml --threads 2 --no-error-bound --force --out "$out/dp" > "$out/dp.log"
fi

results=$out/results.txt
: > "$results"
for i in "${!configs[@]}"; do
  IFS='|' read -r name iterations flags <<<"${configs[$i]}"
  for seed in $seeds; do
    dir=$out/$i-seed$seed
    echo "ablation [$i] $name, training seed $seed" >&2
    start=$(date +%s.%N)
    # shellcheck disable=SC2086  # $flags is a list of arguments
    build/wcs train scenarios/dp2.yaml --seed "$seed" --threads 1 --iterations "$iterations" $stationary $flags \
      --quiet --no-figures --force --out "$dir/train"
    end=$(date +%s.%N)
    build/wcs evaluate scenarios/dp2.yaml --policy-file "$dir/train/policy.json" \
      --policy "dp:$out/dp/dp-table.txt,myopic-optimal" --reference dp --episodes "$episodes" --threads 1 \
      --json > "$dir/eval.json"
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
    learned, myopic = policies["learned"]["paired"], policies["myopic-optimal"]["paired"]
    r = rows.setdefault(name, {"iterations": iterations, "ratios": [], "walls": [], "below": 0, "myopic": myopic["ratio"]})
    r["ratios"].append(learned["ratio"])
    r["walls"].append(float(end) - float(start))
    r["below"] += learned["ratio_ci"][1] < myopic["ratio"]
print("| configuration | iterations | train wall (s), mean | learned / dp, per seed | mean | interval below myopic-optimal's |")
print("|---|---|---|---|---|---|")
for name, r in rows.items():
    n = len(r["ratios"])
    print(f"| {name} | {r['iterations']} | {sum(r['walls']) / n:.1f} | {' '.join(f'{x:.3f}' for x in r['ratios'])} | "
          f"{sum(r['ratios']) / n:.3f} | {r['below']} of {n} |")
some = next(iter(rows.values()))
print(f"\nmyopic-optimal / dp on the same episodes: {some['myopic']:.3f}")
PY

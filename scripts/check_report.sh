#!/usr/bin/env bash
# CI-only (needs Debian's chromium, installed by .ci/run; not part of the README test command):
# `wcs simulate --out` and `wcs evaluate --out` on scenarios/heterogeneous-mix.yaml (6 plants)
# and scenarios/mix-24.yaml (24 plants of three kinds), and `wcs train --out` on paper-noisy (60
# short iterations), write report.html. One headless Chromium (scripts/report_shot.py, over the
# DevTools protocol) loads every report: no console message, log entry or uncaught exception; the
# elements #run, #statistics, #scenario (and #per-plant, #trajectories for simulate/evaluate)
# exist; the expected number of figures is embedded; and it takes a screenshot of the element
# #statistics alone (fails if it is missing) and of the top of the page. mix-24's simulate report
# also gives screenshots of its #fig-per-plant and #fig-trajectory-1 (the 24-colour palette), the
# train report of #fig-learning-curve. `wcs linearisation-study` on pendulum-nonlinear (three
# amplitudes, 100 episodes) gives a screenshot of its #study, a tiny baselines `wcs sweep` (3
# budgets x 2 seeds) of its #summary and #fig-sweep-cost. No src outside the file, no http(s) link.
# Screenshots land in $SHOTS (default: a temporary dir).
#   BUILD_DIR=build SHOTS=docs/figures bash scripts/check_report.sh
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
wcs="$build/wcs"
browser=$(command -v chromium || command -v chromium-browser || true)
[[ -n "$browser" ]] || { echo "check_report: chromium not found (apt-get install chromium)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
shots=${SHOTS:-$tmp}
mkdir -p "$shots"
fail() { echo "check_report: $*" >&2; exit 1; }
jobs="$tmp/jobs.tsv"
: >"$jobs"
# job HTML IDS SHOT_ID OUT PAGE FIGURES
job() { printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$@" >>"$jobs"; }
static_checks() {
  local report=$1 run=$2
  [[ -s "$report" ]] || fail "$run wrote no report.html"
  if grep -Eo 'src="[^"]*"' "$report" | grep -v '^src="data:' | grep -q .; then fail "$run: report.html loads a file"; fi
  if grep -Eq '(src|href)="https?:' "$report"; then fail "$run: report.html needs the network"; fi
  return 0
}

for spec in heterogeneous-mix:200 mix-24:2000; do
  scen=${spec%%:*} episodes=${spec##*:}
  # simulate: three figures and one per chosen episode (0, 1, best, worst: four distinct here).
  "$wcs" simulate "scenarios/$scen.yaml" --policy equal,control-aware,myopic-optimal --episodes "$episodes" \
         --trajectories 0,1,best,worst --out "$tmp/$scen-simulate" >/dev/null
  n=$(($(wc -l <"$tmp/$scen-simulate/trajectories.csv") - 1))
  "$wcs" evaluate "scenarios/$scen.yaml" --episodes "$episodes" --out "$tmp/$scen-evaluate" >/dev/null
  for run in "$scen-simulate" "$scen-evaluate"; do
    static_checks "$tmp/$run/report.html" "$run"
    figures=4
    [[ $run == *-simulate ]] && figures=$((3 + n))
    job "$tmp/$run/report.html" run,statistics,per-plant,trajectories,scenario,fig-cost-distribution statistics \
        "$shots/report-$run-statistics.png" "$shots/report-$run.png" "$figures"
  done
done
job "$tmp/mix-24-simulate/report.html" "" fig-per-plant "$shots/report-mix-24-per-plant.png" - -1
job "$tmp/mix-24-simulate/report.html" "" fig-trajectory-1 "$shots/report-mix-24-trajectory-1.png" - -1

"$wcs" train scenarios/paper-noisy.yaml --iterations 60 --episodes 100 --quiet --out "$tmp/paper-noisy-train" >/dev/null
static_checks "$tmp/paper-noisy-train/report.html" paper-noisy-train
job "$tmp/paper-noisy-train/report.html" run,statistics,scenario statistics "$shots/report-paper-noisy-train-statistics.png" \
    "$shots/report-paper-noisy-train.png" 1
job "$tmp/paper-noisy-train/report.html" "" fig-learning-curve "$shots/report-paper-noisy-train-learning-curve.png" - -1

# linearisation-study: the study's table, the figure, the resolved scenario.
"$wcs" linearisation-study scenarios/pendulum-nonlinear.yaml --amplitudes 0.05,0.2,0.5 --episodes 100 --horizon 100 \
       --quiet --out "$tmp/pendulum-linearisation" >/dev/null
static_checks "$tmp/pendulum-linearisation/report.html" pendulum-linearisation
job "$tmp/pendulum-linearisation/report.html" run,study,scenario,fig-linearisation study \
    "$shots/report-pendulum-linearisation-study.png" "$shots/report-pendulum-linearisation.png" 1

# A tiny baselines sweep (3 budgets x 2 seeds on paper-noisy, 200 episodes): its tables, both
# figures, the sweep file and the resolved base scenario.
cat >"$tmp/tiny-sweep.yaml" <<EOF
name: tiny-budget
base: $PWD/scenarios/paper-noisy.yaml
run: baselines
grid:
  power_budget: [2, 4, 8]
seeds: 2
set:
  test.episodes: 200
EOF
"$wcs" sweep "$tmp/tiny-sweep.yaml" --out "$tmp/tiny-sweep" --quiet >/dev/null
static_checks "$tmp/tiny-sweep/report.html" tiny-sweep
job "$tmp/tiny-sweep/report.html" run,status,summary,runs,sweep-file,scenario,fig-sweep-cost,fig-sweep-ratio summary \
    "$shots/report-tiny-sweep-summary.png" "$shots/report-tiny-sweep.png" 2
job "$tmp/tiny-sweep/report.html" "" fig-sweep-cost "$shots/report-tiny-sweep-cost.png" - -1

SHOT_PROFILE="$tmp/chromium-profile" timeout 300 /usr/bin/python3 scripts/report_shot.py --browser "$browser" "$jobs" ||
  fail "headless chromium: a report failed its check (above)"
# Every screenshot named in the jobs (fields 4 and 5; "-": none) exists and is not empty.
for f in $(awk -F'\t' '{ print $4; if ($5 != "-") print $5 }' "$jobs"); do
  [[ -s "$f" ]] || fail "no screenshot $f"
done
echo "check_report: $(wc -l <"$jobs") checks in headless Chromium passed; screenshots in $shots"

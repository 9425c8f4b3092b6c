#!/usr/bin/env bash
# CI-only (needs Debian's chromium, installed by .ci/run; not part of the README test command):
# `wcs simulate --out` and `wcs evaluate --out` on scenarios/heterogeneous-mix.yaml (6 plants)
# and scenarios/mix-12.yaml (12 plants of three kinds) write report.html; headless Chromium loads each with no console message (errors, failed loads) and
# takes a screenshot; the DOM holds the run table, the statistics table, every figure embedded
# as a data URI and no external resource. Screenshots land in $SHOTS (default: a temporary dir).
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

for spec in heterogeneous-mix:200 mix-12:2000; do
scen=${spec%%:*} episodes=${spec##*:}
"$wcs" simulate "scenarios/$scen.yaml" --policy equal,control-aware,myopic-optimal --episodes "$episodes" \
       --out "$tmp/$scen-simulate" >/dev/null
"$wcs" evaluate "scenarios/$scen.yaml" --episodes "$episodes" --out "$tmp/$scen-evaluate" >/dev/null

for run in "$scen-simulate" "$scen-evaluate"; do
  report="$tmp/$run/report.html"
  [[ -s "$report" ]] || fail "$run wrote no report.html"
  # No resource outside the file: every src is a data URI, no http(s) link.
  if grep -Eo 'src="[^"]*"' "$report" | grep -v '^src="data:' | grep -q .; then fail "$run: report.html loads a file"; fi
  if grep -Eq '(src|href)="https?:' "$report"; then fail "$run: report.html needs the network"; fi
  log="$tmp/$run-chromium.log"
  timeout 120 "$browser" --headless --no-sandbox --disable-gpu --enable-logging=stderr --v=0 --window-size=1200,1600 \
    --screenshot="$shots/report-$run.png" "file://$report" >/dev/null 2>"$log" || fail "$run: chromium failed (see $log)"
  if grep -q "CONSOLE" "$log"; then grep "CONSOLE" "$log" >&2; fail "$run: console messages in report.html"; fi
  [[ -s "$shots/report-$run.png" ]] || fail "$run: no screenshot"
  dom="$tmp/$run-dom.html"
  timeout 120 "$browser" --headless --no-sandbox --disable-gpu --dump-dom "file://$report" >"$dom" 2>/dev/null
  for id in run statistics per-plant scenario; do
    grep -q "id=\"$id\"" "$dom" || fail "$run: the loaded page has no element #$id"
  done
  figures=$(grep -o 'src="data:image/png;base64,' "$dom" | wc -l)
  ((figures == 3)) || fail "$run: $figures embedded figures, expected 3"
  echo "check_report: $run report.html loads without console messages, 3 figures, screenshot $shots/report-$run.png"
done
done

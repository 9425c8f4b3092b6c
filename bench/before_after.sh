#!/bin/bash
# Two builds side by side, interleaved (this VM's speed drifts by 20-40% over minutes and other
# work shares its 2 cores, so the ratios come from alternating runs): the `wcs bench` evaluation
# rows on THREADS threads, the whole-process baseline `wcs simulate` of paper-noisy (20 000 x 40,
# equal, control-aware and myopic-optimal) and `wcs reproduce paper-noisy --preset paper` with its
# phases; wall and CPU (user + system) seconds and peak RSS from /usr/bin/time. Each on the widest
# kernels and with WCS_SIMD_TARGET=avx2. Prints the CPU and the load before and after.
#   bash bench/before_after.sh OLD_WCS NEW_WCS [ROUNDS] [THREADS] [REPRODUCE]
#   (defaults: 2 rounds, 2 threads, REPRODUCE=1; 0 leaves reproduce out)
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
old=$1
new=$2
rounds=${3:-2}
threads=${4:-2}
reproduce=${5:-1}
cd "$root"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, flags: $(grep -o -w 'avx2\|fma\|avx512f' /proc/cpuinfo | sort -u | tr '\n' ' ')"
echo "start $(date -u +%TZ) load $(cut -d' ' -f1-3 /proc/loadavg); $threads threads"
times() { awk '{printf "%s s wall, %.2f s CPU, %s KB", $1, $2 + $3, $4}' "$out/t"; }
for target in default avx2; do
  env=()
  [ "$target" = avx2 ] && env=(WCS_SIMD_TARGET=avx2)
  for r in $(seq "$rounds"); do
    for side in old new; do
      bin=$old
      [ "$side" = new ] && bin=$new
      env "${env[@]}" "$bin" bench --threads "$threads" --only "evaluate paper-noisy" --csv "$out/b.csv" > /dev/null 2>&1
      sed 1d "$out/b.csv" | while IFS=, read -r w m s rest; do
        echo "$target round $r $side bench: $w: $(awk -v s="$s" 'BEGIN {printf "%.1f", 1000 * s}') ms"
      done
      /usr/bin/time -f "%e %U %S %M" -o "$out/t" env "${env[@]}" "$bin" simulate scenarios/paper-noisy.yaml \
        --policy equal,control-aware,myopic-optimal --episodes 20000 --seed 1 --threads "$threads" > /dev/null 2>&1
      echo "$target round $r $side simulate 20000x40 (whole process): $(times)"
      [ "$reproduce" = 1 ] || continue
      /usr/bin/time -f "%e %U %S %M" -o "$out/t" env "${env[@]}" "$bin" reproduce paper-noisy --preset paper \
        --threads "$threads" --out "$out/rep" --force --quiet > "$out/rep.log" 2>&1
      train=$(sed -n 's/.* in \([0-9.]*\) s$/\1/p' "$out/rep.log")
      eval=$(sed -n 's/.*<td>time<\/td><td>\([0-9.]*\) s (evaluation.*/\1/p' "$out/rep/report.html")
      echo "$target round $r $side reproduce --preset paper: $(times);" \
        "phases: pre-training + training $train s, evaluation $eval s, the rest (start, outputs, figures)" \
        "$(awk -v t="$train" -v e="$eval" '{printf "%.2f s", $1 - t - e}' "$out/t")"
    done
  done
done
echo "end $(date -u +%TZ) load $(cut -d' ' -f1-3 /proc/loadavg)"

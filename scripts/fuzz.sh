#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for its share of SECONDS:
#   scripts/fuzz.sh SECONDS [extra libFuzzer flags]
# Targets: scenario_loader_fuzz (scenario files), policy_checkpoint_fuzz (policy files and
# training checkpoints), sweep_file_fuzz (sweep files); each runs SECONDS / 3 (at least 1 s).
# BUILD_DIR (default build-fuzz) holds the build and, per target, the growing corpus
# (corpus/TARGET), the seed corpus (seeds/TARGET) and any crash inputs (crashes/TARGET-*).
# Seeds: scenarios and tests/data (good, bad and fuzz files) for the scenario loader; the bad
# policy files and tests/data/fuzz/policy-checkpoint for the policy/checkpoint readers;
# scenarios/sweeps, the bad sweep files and tests/data/fuzz/sweep for the sweep reader.
# Exit status 0: no crash; otherwise that of the first target that failed, with the input in
# crashes/ (copy it to tests/data/fuzz/ once the bug is fixed: tests/formats/fuzz_regression_test.cc
# runs it).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:?usage: scripts/fuzz.sh SECONDS [libFuzzer flags]}
shift
share=$((seconds / 3))
((share >= 1)) || share=1
build_dir=${BUILD_DIR:-build-fuzz}
# A build directory configured with WCS_FUZZ already (e.g. CI's build-asan) is used as it is.
if ! grep -q '^WCS_FUZZ:BOOL=ON' "$build_dir/CMakeCache.txt" 2>/dev/null; then
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
        -DWCS_FUZZ=ON -DWCS_BUILD_TESTS=OFF >/dev/null
fi
targets=(scenario_loader_fuzz policy_checkpoint_fuzz sweep_file_fuzz)
cmake --build "$build_dir" -j"$(nproc)" --target "${targets[@]}"
mkdir -p "$build_dir/crashes"
for t in "${targets[@]}"; do mkdir -p "$build_dir/corpus/$t" "$build_dir/seeds/$t"; done
cp scenarios/*.yaml tests/data/good/*.yaml tests/data/bad/*.yaml "$build_dir/seeds/scenario_loader_fuzz/"
find tests/data/fuzz -maxdepth 1 -type f ! -name "*.md" -exec cp {} "$build_dir/seeds/scenario_loader_fuzz/" \;
cp tests/data/bad/policy/*.json tests/data/bad/round2/*.json tests/data/fuzz/policy-checkpoint/* "$build_dir/seeds/policy_checkpoint_fuzz/"
cp scenarios/sweeps/*.yaml tests/data/bad/sweeps/*.yaml tests/data/bad/round2/w_*.yaml "$build_dir/seeds/sweep_file_fuzz/"
find tests/data/fuzz/sweep -type f -exec cp {} "$build_dir/seeds/sweep_file_fuzz/" \;
status=0
for t in "${targets[@]}"; do
  dict=()
  [[ $t == scenario_loader_fuzz || $t == sweep_file_fuzz ]] && dict=(-dict=fuzz/scenario.dict)
  echo "fuzz: running $t for $share s (corpus $build_dir/corpus/$t)"
  # -rss_limit_mb bounds memory; -max_len the input size (policy files and checkpoints are longer).
  max_len=8192
  [[ $t == policy_checkpoint_fuzz ]] && max_len=16384
  if ! "$build_dir/$t" "$build_dir/corpus/$t" "$build_dir/seeds/$t" \
      -max_total_time="$share" -max_len="$max_len" -timeout=30 -rss_limit_mb=2048 "${dict[@]}" \
      -artifact_prefix="$build_dir/crashes/$t-" -print_final_stats=1 "$@"; then
    status=1
    echo "fuzz: $t failed; the input is in $build_dir/crashes/"
  fi
done
exit "$status"

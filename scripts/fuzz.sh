#!/usr/bin/env bash
# Builds the libFuzzer target over the scenario loader (clang, ASan + UBSan) and runs it.
#   scripts/fuzz.sh SECONDS [extra libFuzzer flags]
# BUILD_DIR (default build-fuzz) holds the build, the growing corpus (corpus/) and any crash
# inputs (crashes/). The seed corpus is scenarios/ and tests/data/ (good, bad and fuzz files).
# Exit status 0: no crash in SECONDS; otherwise libFuzzer's status, with the input in crashes/
# (copy it to tests/data/fuzz/ once the bug is fixed: tests/formats/fuzz_regression_test.cc runs it).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:?usage: scripts/fuzz.sh SECONDS [libFuzzer flags]}
shift
build_dir=${BUILD_DIR:-build-fuzz}
# A build directory configured with WCS_FUZZ already (e.g. CI's build-asan) is used as it is.
if ! grep -q '^WCS_FUZZ:BOOL=ON' "$build_dir/CMakeCache.txt" 2>/dev/null; then
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
        -DWCS_FUZZ=ON -DWCS_BUILD_TESTS=OFF >/dev/null
fi
cmake --build "$build_dir" -j"$(nproc)" --target scenario_loader_fuzz
mkdir -p "$build_dir/corpus" "$build_dir/crashes" "$build_dir/seeds"
cp scenarios/*.yaml tests/data/good/*.yaml tests/data/bad/*.yaml "$build_dir/seeds/"
find tests/data/fuzz -type f ! -name "*.md" -exec cp {} "$build_dir/seeds/" \;
echo "fuzz: running scenario_loader_fuzz for $seconds s (corpus $build_dir/corpus)"
# Leaks are reported by LeakSanitizer at exit of each crash only; -rss_limit_mb bounds memory.
exec "$build_dir/scenario_loader_fuzz" "$build_dir/corpus" "$build_dir/seeds" \
  -max_total_time="$seconds" -max_len=8192 -timeout=30 -rss_limit_mb=2048 \
  -dict=fuzz/scenario.dict -artifact_prefix="$build_dir/crashes/" -print_final_stats=1 "$@"

#!/usr/bin/env bash
# Checks that an installed wcs works without the source tree: installs the Release build (build/,
# as scripts/setup.sh and scripts/test.sh leave it; built first if missing) into a fresh
# temporary prefix, checks that the installed CMake package names no path of the source or build
# tree, builds examples/ against that prefix alone (find_package(wcs)), and runs its two
# programs (examples/README.md), checking their output against the installed wcs.
#   BUILD_DIR (default build) chooses the build to install.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
build_dir=${BUILD_DIR:-build}
if [[ ! -f $build_dir/CMakeCache.txt ]]; then
  bash scripts/setup.sh
fi
cmake --build "$build_dir" --target wcs -j"$(nproc)" >/dev/null  # what is installed
build_abs=$(cd "$build_dir" && pwd)

tmp=$(mktemp -d "${TMPDIR:-/tmp}/wcs-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "check_install: $*" >&2; exit 1; }
# Debian's python3 checks the JSON; scripts/setup.sh brings it (libsundials-dev depends on it).
[[ -x /usr/bin/python3 ]] || fail "needs /usr/bin/python3 (apt-get install python3)"

cmake --install "$build_dir" --prefix "$prefix" >/dev/null
cmakedir=$(dirname "$(find "$prefix" -name wcsConfig.cmake -print -quit)")
[[ -f $cmakedir/wcsTargets.cmake ]] || fail "no wcsTargets.cmake installed"
if grep -n -F -e "$root" -e "$build_abs" "$cmakedir"/*.cmake; then
  fail "the installed CMake package names the source or build tree (above)"
fi

# The consumer project, from the installed prefix alone.
cmake -S examples -B "$tmp/examples-build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
cmake --build "$tmp/examples-build" -j"$(nproc)" >/dev/null
# Its compile and link lines take headers and libraries from the prefix, never from the trees
# (the example sources themselves sit in examples/).
if grep -h -o -e "-I[^ ]*" -e "-isystem [^ ]*" "$tmp/examples-build/compile_commands.json" | grep -F -e "$root" -e "$build_abs"; then
  fail "examples/ compiles with headers from the source or build tree (above)"
fi
if grep -h -F -e "$root" -e "$build_abs" "$tmp"/examples-build/CMakeFiles/*.dir/link.txt; then
  fail "examples/ links against the source or build tree (above)"
fi

# The installed scenario, run from a directory without scenarios/ in it.
scenario=$prefix/share/wcs/scenarios/paper-noisy.yaml
cmp -s "$scenario" scenarios/paper-noisy.yaml || fail "installed paper-noisy.yaml differs from scenarios/"
compare=$tmp/examples-build/compare_policies
mine=$tmp/examples-build/wcs-with-my-policies
wcs=$prefix/bin/wcs
cd "$tmp"

"$compare" "$scenario" --episodes 400 --seed 3 --json >compare.json
"$compare" "$scenario" --episodes 400 --seed 3 >compare.txt
"$mine" evaluate "$scenario" --policy all-to-best,one-at-a-time,equal,control-aware,myopic-optimal \
        --episodes 400 --seed 3 --json >evaluate.json
"$mine" simulate "$scenario" --policy one-at-a-time,all-to-best,control-aware --episodes 200 --json >simulate.json
"$compare" "$scenario" --episodes 200 --json >compare200.json
"$wcs" simulate "$scenario" --policy control-aware --episodes 200 --json >wcs-simulate.json
set +e
"$mine" simulate "$scenario" --policy one-at-a-time,nope --episodes 10 >/dev/null 2>unknown.err
unknown_status=$?
set -e

# Byte for byte: compare_policies is `evaluate` of the same policies on the same seed.
cmp -s compare.json evaluate.json || fail "compare_policies --json differs from wcs-with-my-policies evaluate --json"
/usr/bin/python3 - "$unknown_status" <<'PY'
import json, math, sys

def fail(msg):
    sys.exit("check_install: " + msg)

names = ["all-to-best", "one-at-a-time", "equal", "control-aware", "myopic-optimal"]
c = json.load(open("compare.json"))
if [p["policy"] for p in c["policies"]] != names:
    fail("compare_policies lists %s, expected %s" % ([p["policy"] for p in c["policies"]], names))
if (c["episodes"], c["seed"], c["compared"], c["ratio_to"]) != (400, 3, "all-to-best", "control-aware"):
    fail("compare_policies header: %s" % {k: c[k] for k in ("episodes", "seed", "compared", "ratio_to")})
P = {p["policy"]: p for p in c["policies"]}
for n, p in P.items():
    for k in ("mean", "std_error", "median", "ratio", "win_rate_of_all-to-best"):
        if not isinstance(p.get(k), (int, float)) or not math.isfinite(p[k]):
            fail("%s: %s is %r" % (n, k, p.get(k)))
    if p["diverged"] != 0 or p["finite_episodes"] != 400 or not p["mean"] > 0 or not 0 < p["std_error"] < p["mean"]:
        fail("%s: implausible statistics %s" % (n, p))
mean = {n: P[n]["mean"] for n in names}
win = {n: P[n]["win_rate_of_all-to-best"] for n in names}
# The paper's ordering of the baselines, and where the two policies of our own fall: all-to-best
# (all power where the myopic gain is largest) beats equal sharing but not the policies that
# spread the power, one-at-a-time (blind to states and fading) is by far the worst.
if not mean["myopic-optimal"] < mean["control-aware"] < mean["equal"]:
    fail("expected myopic-optimal < control-aware < equal, got %s" % mean)
if not mean["control-aware"] < mean["all-to-best"] < mean["equal"] < mean["one-at-a-time"]:
    fail("expected control-aware < all-to-best < equal < one-at-a-time, got %s" % mean)
if win["all-to-best"] != 0.5:
    fail("all-to-best's win rate against itself is %r, expected 0.5" % win["all-to-best"])
if not win["one-at-a-time"] > 0.95:
    fail("all-to-best wins %r of the episodes against one-at-a-time, expected nearly all" % win["one-at-a-time"])
for n in ("control-aware", "myopic-optimal"):
    if not win[n] < 0.05:
        fail("all-to-best wins %r of the episodes against %s, expected nearly none" % (win[n], n))
if abs(P["control-aware"]["ratio"] - 1.0) > 0:
    fail("control-aware's ratio to itself is %r" % P["control-aware"]["ratio"])
if len(set(mean.values())) != len(names):
    fail("two policies have the same mean: %s" % mean)

# The table: two header lines, the column titles, a row per policy in order, the line on the
# intervals.
rows = open("compare.txt").read().splitlines()
if len(rows) != 4 + len(names) or not rows[0].startswith("scenario paper-noisy: 10 plants") \
   or [r.split()[0] for r in rows[3:3 + len(names)]] != names or "intervals" not in rows[-1]:
    fail("unexpected table:\n" + "\n".join(rows))

# wcs-with-my-policies simulate: the policies of our own by name; every one's statistics equal
# those of the same policy in compare_policies (same episodes and seed: common random numbers),
# control-aware's those of the installed wcs.
s = json.load(open("simulate.json"))["policies"]
if [p["policy"] for p in s] != ["one-at-a-time", "all-to-best", "control-aware"]:
    fail("simulate lists %s" % [p.get("policy") for p in s])
c200 = {p["policy"]: p for p in json.load(open("compare200.json"))["policies"]}
w = json.load(open("wcs-simulate.json"))["policies"][0]
for p in s:
    if p["episodes"] != 200 or p["diverged"] != 0 or not math.isfinite(p["mean"]):
        fail("simulate: %s" % p)
    for k in ("mean", "std_error", "median"):
        if p[k] != c200[p["policy"]][k]:
            fail("simulate %s %s = %r, compare_policies %r" % (p["policy"], k, p[k], c200[p["policy"]][k]))
for k in ("mean", "std_error", "median", "std_dev"):
    if s[2][k] != w[k]:
        fail("control-aware %s: %r with the policies of our own, %r from the installed wcs" % (k, s[2][k], w[k]))

# An unknown name: exit 2 and one line naming every registered policy.
err = open("unknown.err").read()
if int(sys.argv[1]) != 2 or err.count("\n") != 1 or \
   "unknown policy 'nope', expected one of equal, control-aware, myopic-optimal, round-robin, largest-x-first, max-weight, one-at-a-time, all-to-best" not in err:
    fail("unknown policy: exit %s, stderr %r" % (sys.argv[1], err))

print("check_install: %s" % ", ".join("%s %.1f" % (n, mean[n]) for n in names))
PY
# The Python package from the prefix alone (not the user's site-packages, not the build), from a
# folder outside the trees: the same control-aware statistics as the installed wcs.
if grep -q "^WCS_PYTHON:BOOL=ON" "$build_abs/CMakeCache.txt"; then
  site=$(dirname "$(find "$prefix" -path "*/site-packages/wcs/__init__.py" -print -quit)")
  [[ -d $site ]] || fail "the Python package wcs was not installed under $prefix"
  PYTHONPATH=$(dirname "$site") PYTHONNOUSERSITE=1 /usr/bin/python3 - "$scenario" "$site" <<'PY'
import json, sys
import wcs
if not wcs.__file__.startswith(sys.argv[2]):
    sys.exit("check_install: import wcs found %s, not the installed package" % wcs.__file__)
r = wcs.simulate(wcs.load_scenario(sys.argv[1]), policies=["control-aware"], episodes=200)
w = json.load(open("wcs-simulate.json"))["policies"][0]
if r["policies"][0]["mean"] != w["mean"]:
    sys.exit("check_install: Python's control-aware mean %r, the installed wcs's %r" % (r["policies"][0]["mean"], w["mean"]))
print("check_install: Python package %s from %s" % (wcs.__version__, wcs.__file__))
PY
fi
echo "check_install: installed package, examples/ and its programs OK"

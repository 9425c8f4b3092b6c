#!/usr/bin/python3
"""Paired ratio of mean test costs of two policies from two eval.csv files.

  scripts/paired_ratio.py A.csv[:POLICY] B.csv[:POLICY]

Each file is an `eval.csv` of `wcs evaluate` or `wcs reproduce` (columns episode, policy, cost,
...); POLICY defaults to `learned`. The two runs must share the test episodes (same scenario seed
and test set: common random numbers), so episode e of A and episode e of B saw the same draws;
the script refuses files whose episode sets differ. It prints mean(A) / mean(B) with its 95%
interval by the delta method on the paired per-episode costs (docs/statistics.md), and the mean
paired difference with its standard error. Diverged episodes (infinite cost) are refused.
"""

import csv
import math
import sys


def load(spec):
    path, _, policy = spec.partition(":")
    policy = policy or "learned"
    costs = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["policy"] == policy:
                costs[int(row["episode"])] = float(row["cost"])
    if not costs:
        sys.exit(f"{path}: policy: expected rows of policy '{policy}', found none")
    return path, policy, costs


def main(argv):
    if len(argv) != 3:
        sys.exit("usage: scripts/paired_ratio.py A.csv[:POLICY] B.csv[:POLICY]")
    pa, na, a = load(argv[1])
    pb, nb, b = load(argv[2])
    if a.keys() != b.keys():
        sys.exit(f"{pa} and {pb}: episode: expected the same test episodes in both files, got {len(a)} and {len(b)}")
    eps = sorted(a)
    xa = [a[e] for e in eps]
    xb = [b[e] for e in eps]
    if not all(math.isfinite(v) for v in xa + xb):
        sys.exit("cost: expected finite costs (no diverged episode), got inf or nan")
    n = len(eps)
    ma, mb = sum(xa) / n, sum(xb) / n
    r = ma / mb
    # Delta method: Var(mean_a / mean_b) ~ Var(mean(a - r b)) / mean_b^2.
    d = [u - r * v for u, v in zip(xa, xb)]
    md = sum(d) / n
    var = sum((x - md) ** 2 for x in d) / (n - 1)
    se_r = math.sqrt(var / n) / mb
    diff = [u - v for u, v in zip(xa, xb)]
    mdiff = sum(diff) / n
    se_diff = math.sqrt(sum((x - mdiff) ** 2 for x in diff) / (n - 1) / n)
    print(f"A = {pa}:{na}, B = {pb}:{nb}, {n} paired episodes")
    print(f"mean A {ma:.6g}, mean B {mb:.6g}")
    print(f"A / B = {r:.4f} [{r - 1.96 * se_r:.4f}, {r + 1.96 * se_r:.4f}] (95%, delta method)")
    print(f"A - B = {mdiff:.6g} (SE {se_diff:.3g})")


if __name__ == "__main__":
    main(sys.argv)

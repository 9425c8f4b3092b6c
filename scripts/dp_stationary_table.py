#!/usr/bin/env python3
"""Rewrites a `wcs dp` table (dp-table.txt) so that every step uses the next-value table of one
step S: the DP's greedy policy with a fixed horizon to go, a stationary policy. The last step
(T - 1, whose next value is zero) is kept. The result is a valid table for `--policy dp:FILE`
(docs/optimality.md, "Stationary policies and the time input").

    scripts/dp_stationary_table.py IN OUT S
"""
import sys


def main(argv):
    if len(argv) != 4:
        sys.exit("usage: scripts/dp_stationary_table.py IN OUT S")
    src, dst, s = argv[1], argv[2], int(argv[3])
    head, steps, tail, cur = [], {}, [], None
    for line in open(src).read().split("\n"):
        if line.startswith("step "):
            cur = int(line.split()[1])
            steps[cur] = []
        elif line == "end":
            cur = None
            tail.append(line)
        elif cur is None:
            (tail if steps else head).append(line)
        else:
            steps[cur].append(line)
    last = len(steps) - 1
    if not 0 <= s < last:
        sys.exit(f"dp_stationary_table.py: S must be in [0, {last - 1}], got {s}")
    out = list(head)
    for t in range(len(steps)):
        out.append(f"step {t}")
        out.extend(steps[s] if t < last else steps[t])
    out.extend(tail)
    with open(dst, "w") as f:
        f.write("\n".join(out))


if __name__ == "__main__":
    main(sys.argv)

#!/usr/bin/python3
"""Library dependency graph of wcs from its `#include "..."` lines.

Scans every .h/.cc under the library folders (common/ plants/ channel/ policy/ rl/ formats/
studies/ app/) and the public headers (include/wcs/<lib>/), maps each file and each included
header to its library (include/wcs/<lib>/... and <lib>/... both belong to <lib>; wcs/version.h
belongs to common), and prints the edges "from -> to (count)".

Layering: common < {plants, channel} < policy < rl < formats < studies < app. A library may
include headers of its own library and of libraries below it; plants and channel must not
include each other; policy includes neither plants nor channel. A violation is printed as
FILE:LINE and the exit status is 1.

Usage: include_graph.py [--check] [--dot]
  (no option)  print the graph as text and check the layering
  --check      the same (the form registered with ctest)
  --dot        print the graph as Graphviz dot (and still check)
"""

import os
import re
import sys
from collections import Counter

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIBS = ["common", "plants", "channel", "policy", "rl", "formats", "studies", "app"]
# Rank: a library may include only libraries of strictly lower rank (or itself).
RANK = {"common": 0, "plants": 1, "channel": 1, "policy": 2, "rl": 3, "formats": 4,
        "studies": 5, "app": 6}
# policy must include neither plants nor channel: with the ranks above they are below it,
# so they are forbidden explicitly.
FORBIDDEN = {("policy", "plants"), ("policy", "channel")}
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def library_of_path(rel):
    """Library of a path relative to the root (source file) or None."""
    parts = rel.replace(os.sep, "/").split("/")
    if parts[0] == "include" and len(parts) >= 3 and parts[1] == "wcs":
        if parts[2] == "version.h":
            return "common"
        return parts[2] if parts[2] in LIBS else None
    return parts[0] if parts[0] in LIBS else None


def library_of_include(name, including_lib):
    """Library of an included header name, or None if it is not a wcs header."""
    parts = name.split("/")
    if parts[0] == "wcs":
        if len(parts) == 2 and parts[1] == "version.h":
            return "common"
        if len(parts) >= 3 and parts[1] in LIBS:
            return parts[1]
        return None
    if parts[0] in LIBS and len(parts) >= 2:
        return parts[0]
    if len(parts) == 1:  # "x.h" beside the including source
        return including_lib
    return None


def allowed(src, dst):
    if src == dst:
        return True
    if (src, dst) in FORBIDDEN:
        return False
    return RANK[dst] < RANK[src]


def scan():
    edges = Counter()
    violations = []
    roots = LIBS + [os.path.join("include", "wcs")]
    for top in roots:
        for dirpath, _, files in os.walk(os.path.join(ROOT, top)):
            for f in sorted(files):
                if not f.endswith((".h", ".cc")):
                    continue
                path = os.path.join(dirpath, f)
                rel = os.path.relpath(path, ROOT)
                src = library_of_path(rel)
                if src is None:
                    continue
                with open(path, encoding="utf-8", errors="replace") as fh:
                    for lineno, line in enumerate(fh, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        dst = library_of_include(m.group(1), src)
                        if dst is None:
                            continue
                        if dst != src:
                            edges[(src, dst)] += 1
                        if not allowed(src, dst):
                            violations.append(f'{rel}:{lineno}: {src} includes "{m.group(1)}" '
                                              f"of {dst}, which is not below it")
    return edges, violations


def print_text(edges):
    print("Library include graph (from -> to: number of #include lines)")
    print("order: common < {plants, channel} < policy < rl < formats < studies < app")
    for src in LIBS:
        outs = sorted((RANK[d], d, n) for (s, d), n in edges.items() if s == src)
        if outs:
            print(f"  {src:8} -> " + ", ".join(f"{d} ({n})" for _, d, n in outs))
        else:
            print(f"  {src:8} -> (nothing)")


def print_dot(edges):
    print("digraph wcs {")
    print("  rankdir=BT;")
    for lib in LIBS:
        print(f'  "{lib}";')
    for (s, d), n in sorted(edges.items(), key=lambda e: (RANK[e[0][0]], e[0][0], RANK[e[0][1]], e[0][1])):
        print(f'  "{s}" -> "{d}" [label="{n}"];')
    print("}")


def main(argv):
    unknown = [a for a in argv if a not in ("--check", "--dot", "-h", "--help")]
    if unknown or "-h" in argv or "--help" in argv:
        print(__doc__, file=sys.stdout if not unknown else sys.stderr)
        return 0 if not unknown else 2
    edges, violations = scan()
    if "--dot" in argv:
        print_dot(edges)
    else:
        print_text(edges)
    if violations:
        for v in violations:
            print(v, file=sys.stderr)
        print(f"{len(violations)} layering violation(s)", file=sys.stderr)
        return 1
    if "--dot" not in argv:
        print("no library includes a header of a library above it")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

#!/usr/bin/env python3
"""Checks that every per-target kernel object (CMake wcs_simd_kernels) defines external symbols
only in its target's namespace (wcs::...::avx512::, wcs::...::avx2::).

An inline function or template instantiation that is not in the target's namespace (std::min,
a container's methods, an Eigen expression) is emitted under the same name by every target's
object and by the baseline code, and the linker keeps any one of them: an AVX-512 copy could
then run on an AVX2 machine. Usage: check_simd_objects.py OBJECT...; the target is read from the
object's CMake folder name (..._<target>.dir)."""
import re
import subprocess
import sys


def main(paths):
    bad = []
    for path in paths:
        m = re.search(r"_(avx512|avx2)\.dir/", path)
        if not m:
            bad.append(f"{path}: no target in the object's folder name")
            continue
        target = m.group(1)
        out = subprocess.run(["nm", "-C", "--defined-only", "--extern-only", path], check=True,
                             capture_output=True, text=True).stdout
        for line in out.splitlines():
            parts = line.split(maxsplit=2)
            if len(parts) < 3:
                continue
            name = parts[2]
            # RTTI of a function type (UBSan's -fsanitize=function emits it, weak, for every
            # function signature): data that names a type, no code, the same in every object.
            if name.startswith(("typeinfo for ", "typeinfo name for ")):
                continue
            if f"::{target}::" not in name:
                bad.append(f"{path}: {parts[1]} {name} is outside namespace ...::{target}::")
    for b in bad:
        print(b)
    print(f"check_simd_objects: {len(paths)} objects, {len(bad)} problems")
    return 1 if bad or not paths else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

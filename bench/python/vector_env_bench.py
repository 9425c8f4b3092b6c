#!/usr/bin/python3
"""Throughput of wcs.VectorEnv.step against a vectorised NumPy implementation of the same
environment (numpy_env.py) and against the C++ simulator on the same work (docs/python.md,
docs/performance.md).

Work: paper-noisy (10 scalar plants), 4096 environments, the equal allocation (fixed actions, so
only the environment is timed), 2 threads. Figures are plant-steps per second (environments x
plants x steps); the CPU and its vector extensions are printed with them.

    /usr/bin/python3 bench/python/vector_env_bench.py [--envs 4096] [--threads 2] [--seconds 2]
"""

import argparse
import json
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wcs  # noqa: E402
from numpy_env import NumpyScalarEnv  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def cpu():
    model, flags = platform.processor(), set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and not model:
                    model = line.split(":", 1)[1].strip()
                elif line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    break
    except OSError:
        pass
    ext = [e for e in ("avx2", "fma", "avx512f", "avx512dq", "avx512bw", "avx512vl") if e in flags]
    return model, ext


def timed(fn, seconds):
    """Calls fn() until `seconds` have passed (after one warm-up call); returns calls per second."""
    fn()
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return n / dt


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--envs", type=int, default=4096)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=2.0, help="time per measurement")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    args = ap.parse_args()

    sc = wcs.load_scenario(os.path.join(ROOT, "scenarios", "paper-noisy.yaml"))
    n, m = args.envs, sc.m
    a = np.full((n, m), sc.power_budget / m)

    env = wcs.VectorEnv(sc, num_envs=n, seed=1, threads=args.threads)
    env.reset()
    wcs_rate = timed(lambda: env.step(a), args.seconds) * n * m

    peer = NumpyScalarEnv(sc, n, seed=1)
    peer.reset()
    numpy_rate = timed(lambda: peer.step(a), args.seconds) * n * m

    # The C++ simulator on the same work: n episodes of the test horizon under the equal policy
    # (10 bootstrap resamples, the fewest allowed: the statistics are not the simulator's work).
    T = sc.test_horizon
    sim_rate = timed(lambda: wcs.simulate(sc, policies=["equal"], episodes=n, threads=args.threads, resamples=10),
                     args.seconds) * n * T * m

    model, ext = cpu()
    out = {
        "cpu": model, "vector_extensions": ext, "threads": args.threads, "envs": n, "plants": m,
        "plant_steps_per_s": {"wcs.VectorEnv.step": wcs_rate, "numpy": numpy_rate, "c++ simulator": sim_rate},
        "ratio_to_numpy": wcs_rate / numpy_rate, "share_of_simulator": wcs_rate / sim_rate,
    }
    print(f"CPU: {model} ({' '.join(ext) or 'no AVX'}); {args.threads} threads; paper-noisy, {n} environments x {m} plants")
    print(f"  wcs.VectorEnv.step   {wcs_rate:14.4g} plant-steps/s")
    print(f"  NumPy environment    {numpy_rate:14.4g} plant-steps/s   (VectorEnv: {wcs_rate / numpy_rate:.1f}x)")
    print(f"  C++ simulator        {sim_rate:14.4g} plant-steps/s   (VectorEnv: {100 * wcs_rate / sim_rate:.0f}% of it)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Where a learned policy and the DP policy disagree, on the states the learned policy visits.

    PYTHONPATH=build/python scripts/dp_disagreement.py SCENARIO POLICY_JSON DP_TABLE [--episodes N] [--seed S]

Runs N episodes of SCENARIO (a two-plant scenario `wcs dp` solves, such as scenarios/dp2.yaml)
with the learned policy of POLICY_JSON through wcs.VectorEnv, and at every step also asks the DP
policy (`dp:DP_TABLE`) what it would allocate in the same state. Prints plant 2's share of the
budget under both, overall, by time and by regime (the state's scale, the plants' state ratio,
the ratio of their fadings), and the share of states where the two differ by more than 0.3 of the
budget. docs/optimality.md ("The log-fading feature") shows its output for dp2.
"""
import argparse
import sys

import numpy as np

try:
    import wcs
except ImportError:
    sys.exit("dp_disagreement.py: cannot import wcs; run with PYTHONPATH=build/python (see docs/python.md)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("policy_json")
    ap.add_argument("dp_table")
    ap.add_argument("--episodes", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args()
    sc = wcs.load_scenario(a.scenario)
    dp = wcs.make_policy(sc, "dp:" + a.dp_table)
    learned = wcs.load_policy(a.policy_json, sc)
    env = wcs.VectorEnv(sc, a.episodes, seed=a.seed)
    obs, infos = env.reset()
    T = sc.test_horizon
    rows = []
    for t in range(T):
        p_dp, p_l = dp(obs, infos), learned(obs, infos)
        if p_dp.shape[1] != 2:
            sys.exit("dp_disagreement.py: expected a two-plant scenario, got %d plants" % p_dp.shape[1])
        rows.append(np.column_stack([np.full(a.episodes, t), obs["x"], obs["h"], p_dp, p_l]))
        obs, _, _, _, infos = env.step(p_l)
    R = np.vstack(rows)
    t, x, h, p_dp, p_l = R[:, 0], R[:, 1:3], R[:, 3:5], R[:, 5:7], R[:, 7:9]
    f_dp = p_dp[:, 1] / p_dp.sum(1)
    f_l = p_l[:, 1] / p_l.sum(1)
    d = f_dp - f_l
    big = np.abs(d) > 0.3
    print(f"{a.episodes} episodes x {T} steps of the learned policy, seed {a.seed}")
    print(f"plant 2's share of the budget: dp {f_dp.mean():.3f}, learned {f_l.mean():.3f}")
    print(f"states where dp gives one plant over 98%: {np.mean((f_dp < 0.02) | (f_dp > 0.98)):.3f}; "
          f"the learned policy: {np.mean((f_l < 0.02) | (f_l > 0.98)):.3f}")
    print(f"states where the shares differ by more than 0.3: {big.mean():.3f} "
          f"(dp gives plant 2 more: {np.mean(d > 0.3):.3f}, less: {np.mean(d < -0.3):.3f})")

    def table(title, values, edges):
        print(title)
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (values >= lo) & (values < hi)
            if not m.any():
                continue
            print(f"  [{lo:g}, {hi:g}): states {m.mean():.3f}, differ {big[m].mean():.3f} "
                  f"(dp more {np.mean(d[m] > 0.3):.3f}, less {np.mean(d[m] < -0.3):.3f})")

    table("by step t:", t, [0, 5, 15, 25, 35, T])
    table("by log10 ||x||^2:", np.log10((x ** 2).sum(1) + 1e-300), [-np.inf, 0, 1, 2, 3, np.inf])
    table("by |x2| / (|x1| + |x2|):", np.abs(x[:, 1]) / (np.abs(x).sum(1) + 1e-300), [0, 0.2, 0.4, 0.6, 0.8, 1.01])
    with np.errstate(divide="ignore"):
        table("by ln(h2 / h1):", np.log(h[:, 1]) - np.log(h[:, 0]), [-np.inf, -2, -0.5, 0.5, 2, np.inf])


if __name__ == "__main__":
    main()

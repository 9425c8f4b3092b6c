#!/usr/bin/python3
"""Plots one episode of a scenario under a policy with matplotlib: every plant's state, its
power and its packets (docs/python.md).

    /usr/bin/python3 examples/python/plot_trajectory.py scenarios/paper-noisy.yaml \
        --policy control-aware --episode 0 --out trajectory.png
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt
import numpy as np

import wcs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--policy", default="control-aware", help="a registered policy (%s)" % ", ".join(wcs.policy_names()))
    ap.add_argument("--episode", type=int, default=0, help="which episode of the seed")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--out", default="trajectory.png")
    args = ap.parse_args()

    sc = wcs.load_scenario(args.scenario)
    policy = wcs.make_policy(sc, args.policy)
    # The vector environment's environment e runs episode e of the seed: run episodes 0..E and
    # keep the last.
    env = wcs.VectorEnv(sc, num_envs=args.episode + 1, seed=args.seed)
    obs, infos = env.reset()
    T, e = env.horizon, args.episode
    t_axis = np.arange(T + 1) * sc.sample_period
    x = [infos["x"][e]]
    p, arrived = [], []
    for _ in range(T):
        a = policy(obs, infos)
        obs, _, _, truncated, infos = env.step(a)
        p.append(a[e])
        arrived.append(infos["success"][e])
        x.append(infos["final_info"]["x"][e] if truncated[e] else infos["x"][e])
    x, p, arrived = np.array(x), np.array(p), np.array(arrived)

    names, offsets = sc.plant_names, sc.state_offsets
    x_star = np.concatenate([d["x_star"] for d in sc.discretise()])
    x = x - x_star  # deviations from the operating points, which the controllers regulate to 0
    colours = plt.cm.tab20(np.linspace(0, 1, max(20, sc.m)))[: sc.m]
    fig, (ax_x, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(9, 6), constrained_layout=True)
    for i, name in enumerate(names):
        ax_x.plot(t_axis, x[:, offsets[i]], color=colours[i], label=name)
        ax_p.step(t_axis[:-1], p[:, i], where="post", color=colours[i])
        lost = arrived[:, i] == 0
        ax_p.plot(t_axis[:-1][lost], p[lost, i], "x", color=colours[i], markersize=4)
    ax_x.set_ylabel("x - x* (first component)")
    ax_x.set_title(f"{sc.name}: episode {e} under {args.policy} (x: packet lost)")
    ax_p.set_ylabel("power")
    ax_p.set_xlabel("time (s)")
    ax_x.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", ncol=1 + sc.m // 16)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {os.path.abspath(args.out)}: {sc.m} plants, {T} steps, "
          f"{int(arrived.sum())} of {arrived.size} packets arrived")
    return 0


if __name__ == "__main__":
    sys.exit(main())

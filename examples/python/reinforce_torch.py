#!/usr/bin/python3
"""REINFORCE in PyTorch on wcs.VectorEnv: learns a power allocation for the paper's noisy
experiment (10 plants, budget 3, observation noise 0.4) and compares it with the baselines on
2000 common-random-number test episodes (docs/python.md).

The policy is one small network shared by all plants: plant i's features (its observed state
and fading) and a learned offset of plant i give a logit z_i, and the powers are
p = p_max softmax(z + sigma eps), eps ~ N(0, I), a Gaussian-softmax policy as in the paper, with
the exploration sigma annealed from 1 to 0.1. The gradient is REINFORCE's: the advantage of a
step is the log of its discounted cost-to-go (gamma 0.9) minus a baseline fitted to the state by
least squares, normalised.

    /usr/bin/python3 examples/python/reinforce_torch.py --out runs/torch
"""

import argparse
import json
import os
import sys
import time

import numpy as np
import torch

import wcs


class SharedPlantNet(torch.nn.Module):
    """logit_i = MLP(features of plant i) with a learned per-plant offset in the first layer
    (the same as feeding a one-hot plant index, without the wide input)."""

    def __init__(self, m, hidden=64):
        super().__init__()
        self.first = torch.nn.Linear(3, hidden)
        self.plant = torch.nn.Parameter(torch.zeros(m, hidden))
        self.rest = torch.nn.Sequential(torch.nn.Tanh(), torch.nn.Linear(hidden, hidden), torch.nn.Tanh(),
                                        torch.nn.Linear(hidden, 1))

    def forward(self, x, h):
        """x, h: (N, m) observed states and fading -> logits (N, m)."""
        f = torch.stack([torch.log1p(x * x), x.abs() / (1 + x.abs()), h], dim=-1)
        return self.rest(self.first(f) + self.plant).squeeze(-1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default=os.path.join(os.path.dirname(__file__), "..", "..", "scenarios",
                                                        "paper-noisy.yaml"))
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--envs", type=int, default=512, help="episodes per iteration")
    ap.add_argument("--horizon", type=int, default=None, help="training horizon (default: the test horizon)")
    ap.add_argument("--gamma", type=float, default=0.9, help="discount of the cost-to-go")
    ap.add_argument("--lr", type=float, default=2e-3, help="Adam learning rate (cosine-annealed to 1e-4)")
    ap.add_argument("--test-episodes", type=int, default=2000)
    ap.add_argument("--threads", type=int, default=1, help="threads of PyTorch and of the environment")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=None, help="folder for result.json")
    args = ap.parse_args()

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    sc = wcs.load_scenario(args.scenario)
    m, p_max = sc.m, sc.power_budget
    env = wcs.VectorEnv(sc, num_envs=args.envs, seed=args.seed + 1000, horizon=args.horizon, threads=args.threads)
    T = env.horizon
    net = SharedPlantNet(m)  # float32, PyTorch's default: the environment takes float32 powers
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, args.iterations, eta_min=1e-4)
    t0 = time.time()
    for it in range(args.iterations):
        sigma = 1.0 * (0.1 / 1.0) ** (it / max(1, args.iterations - 1))  # exploration 1 -> 0.1
        obs, _ = env.reset()
        logps, costs, xs = [], [], []
        for _ in range(T):
            x = torch.from_numpy(obs["x"]).float()
            xs.append(x)
            h = torch.from_numpy(obs["h"]).float()
            mu = net(x, h)
            z = (mu + sigma * torch.randn_like(mu)).detach()
            logps.append((-(z - mu) ** 2 / (2 * sigma * sigma)).sum(dim=1))
            p = p_max * torch.softmax(z, dim=1)
            obs, rewards, _, _, _ = env.step(p.numpy())
            costs.append(-rewards)
        c = torch.from_numpy(np.stack(costs)).float()   # (T, N) stage costs r_{t+1}
        # Discounted cost-to-go of every step, on a log scale (the costs are heavy-tailed: this
        # makes the gradient follow relative improvements), minus a baseline fitted to the state
        # by least squares (log x^2 of every plant and the step), normalised.
        togo = torch.zeros_like(c)
        acc = torch.zeros(c.shape[1])
        for t in reversed(range(T)):
            acc = c[t] + args.gamma * acc
            togo[t] = acc
        g = torch.log(togo + 1e-6).reshape(-1)
        feats = torch.cat([torch.log1p(torch.stack(xs) ** 2),
                           torch.linspace(0, 1, T).reshape(T, 1, 1).expand(T, c.shape[1], 1),
                           torch.ones(T, c.shape[1], 1)], dim=-1).reshape(T * c.shape[1], -1)
        w = torch.linalg.lstsq(feats, g.unsqueeze(1)).solution
        adv = (g - (feats @ w).squeeze(1)).reshape(T, -1)
        adv = adv / (adv.std() + 1e-8)
        loss = (adv * torch.stack(logps)).mean()        # minimise the cost
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
        opt.step()
        sched.step()
        if (it + 1) % 50 == 0 or it == 0:
            print(f"iteration {it + 1:4d}: mean test-horizon cost {np.stack(costs).sum(0).mean():10.2f}, "
                  f"sigma {sigma:.3f}", flush=True)
    train_seconds = time.time() - t0

    @torch.no_grad()
    def learned(obs):
        mu = net(torch.from_numpy(obs["x"]).float(), torch.from_numpy(obs["h"]).float())
        return (p_max * torch.softmax(mu, dim=1)).numpy()

    r = wcs.evaluate(sc, policies={"torch": learned}, episodes=args.test_episodes, seed=sc.seed,
                     threads=args.threads)
    c = r["costs"]
    # Paired ratio of means to control-aware on the same episodes, with a 95% interval from the
    # delta method (the costs are paired: every policy ran the same draws).
    a, b = c["torch"], c["control-aware"]
    ratio = a.mean() / b.mean()
    d = a / b.mean() - ratio * b / b.mean()
    half = 1.96 * d.std(ddof=1) / np.sqrt(len(a))
    print(f"trained {args.iterations} iterations x {args.envs} episodes x {T} steps in {train_seconds:.1f} s")
    for p in r["policies"]:
        print(f"  {p['policy']:16s} mean test cost {p['mean']:10.2f}  (SE {p['std_error']:.2f})")
    print(f"torch / control-aware = {ratio:.3f}, 95% paired interval [{ratio - half:.3f}, {ratio + half:.3f}]")
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        summary = {k: v for k, v in r.items() if k not in ("costs", "discounted_costs", "diverged_episodes")}
        summary.update(train_seconds=train_seconds, ratio_to_control_aware=ratio,
                       ratio_interval=[ratio - half, ratio + half], iterations=args.iterations, envs=args.envs,
                       seed=args.seed, scenario=sc.resolved_yaml())
        with open(os.path.join(args.out, "result.json"), "w") as f:
            json.dump(summary, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

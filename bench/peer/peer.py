#!/usr/bin/python3
"""The side-by-side peer of docs/performance.md: paper-noisy's REINFORCE iteration and evaluation
written the way a competent researcher writes them in PyTorch (vectorised over episodes), plus the
baseline evaluation in numpy. Same system, network, head, loss and optimiser as wcs:

  10 scalar plants x+ = a x + b u + w, a = e^{alpha Ts}, b = (a - 1) / alpha, alpha = linspace(0.5, 2, 10),
  Ts = 0.1, discrete LQR (Q = 1, R = 0.1), W = 1, S0 = 1, stage cost sum x^2, h ~ Exp(1),
  packet success w.p. 1 - exp(-h p), lost packet -> u = 0, x_obs = x + N(0, 0.4), h_obs = h + N(0, 0.4),
  p_max = 3, discount 0.95. Policy: central MLP 21-64-64-10 (ReLU) on the scale-invariant features
  [|x|/s, log s, h_obs] (s = ||x_obs||), fixed normalisation, Gaussian logits a = mu + sigma z,
  p = p_max softmax(a). REINFORCE with log-cost returns, the state-scale baseline, per-step advantage
  normalisation, gradient-norm clip 1, Adam. Initial states scaled log-uniformly in [0.5, 20].

Prints one CSV line per workload: name,seconds_per_run,sample_steps_per_run (median of repeats).
"""
import argparse
import math
import statistics
import sys
import time

import numpy as np

M, TS, PMAX, GAMMA = 10, 0.1, 3.0, 0.95
VX, VH = 0.4, 0.4


def plant_constants():
    alpha = np.linspace(0.5, 2.0, M)
    a = np.exp(alpha * TS)
    b = np.expm1(alpha * TS) / alpha
    q, r = 1.0, 0.1
    c = r - a * a * r - q * b * b
    disc = np.sqrt(c * c + 4.0 * b * b * q * r)
    P = np.where(c > 0, 2.0 * q * r / (c + disc), (-c + disc) / (2.0 * b * b))
    K = a * b * P / (r + b * b * P)
    return a, b, K


def timed(fn, repeats, min_time):
    fn()  # warm-up
    times, total = [], 0.0
    while len(times) < repeats or total < min_time:
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        times.append(dt)
        total += dt
    return statistics.median(times)


# ---------------------------------------------------------------------------------------------
# PyTorch
# ---------------------------------------------------------------------------------------------

def torch_peer(args):
    import torch
    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    dt = torch.float64 if args.dtype == "float64" else torch.float32
    a_np, b_np, K_np = plant_constants()
    a = torch.tensor(a_np, dtype=dt)
    b = torch.tensor(b_np, dtype=dt)
    K = torch.tensor(K_np, dtype=dt)
    Md = torch.tensor(a_np ** 2 - (a_np - b_np * K_np) ** 2, dtype=dt)  # myopic gain D = M x^2
    TINY, HUGE = torch.finfo(dt).tiny, torch.finfo(dt).max  # 1e-300 / 1e300 overflow in float32

    net = torch.nn.Sequential(torch.nn.Linear(2 * M + 1, 64), torch.nn.ReLU(), torch.nn.Linear(64, 64),
                              torch.nn.ReLU(), torch.nn.Linear(64, M)).to(dt)
    with torch.no_grad():
        net[4].weight.mul_(0.01)
        net[4].bias.zero_()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    feat_off = torch.zeros(2 * M + 1, dtype=dt)
    feat_scale = torch.ones(2 * M + 1, dtype=dt)

    def features(x_obs, h_obs):
        s = x_obs.norm(dim=1, keepdim=True).clamp_min(1e-12)
        f = torch.cat([(x_obs / s).abs(), s.log(), h_obs], dim=1)
        return (f - feat_off) / feat_scale

    def observe(x, n):
        h = torch.empty(n, M, dtype=dt).exponential_(1.0)
        x_obs = x + math.sqrt(VX) * torch.randn(n, M, dtype=dt)
        h_obs = h + math.sqrt(VH) * torch.randn(n, M, dtype=dt)
        return h, x_obs, h_obs

    def step(x, h, p, n):
        ok = torch.rand(n, M, dtype=dt) < -torch.expm1(-h * p)
        u = torch.where(ok, -K * x, torch.zeros((), dtype=dt))
        x = a * x + b * u + torch.randn(n, M, dtype=dt)
        return x, (x * x).sum(dim=1)

    # Input normalisation from heuristic rollouts (as wcs does before training).
    with torch.no_grad():
        n = 300
        x = torch.randn(n, M, dtype=dt)
        fs = []
        for t in range(10):
            h, xo, ho = observe(x, n)
            fs.append(features(xo, ho))
            p = xo.abs() / xo.abs().sum(dim=1, keepdim=True) * PMAX
            x, _ = step(x, h, p, n)
        f = torch.cat(fs)
        feat_off.copy_(f.mean(0))
        feat_scale.copy_(f.std(0).clamp_min(1e-6))

    def train_iteration(N, T, sigma=1.0):
        scale = torch.exp(math.log(0.5) + (math.log(20.0) - math.log(0.5)) * torch.rand(N, 1, dtype=dt))
        x = scale * torch.randn(N, M, dtype=dt)
        logp, costs, logscale = [], [], []
        for t in range(T):
            h, xo, ho = observe(x, N)
            mu = net(features(xo, ho))
            z = torch.randn(N, M, dtype=dt)
            act = (mu + sigma * z).detach()
            logp.append((-0.5 * ((act - mu) / sigma) ** 2).sum(dim=1) - M * math.log(sigma))
            p = PMAX * torch.softmax(act, dim=1)
            logscale.append(xo.pow(2).sum(dim=1).clamp_min(TINY).log())
            x, r = step(x, h, p, N)
            costs.append(r)
        with torch.no_grad():
            c = torch.stack(costs, 1).clamp_min(TINY).log()
            L = torch.stack(logscale, 1)
            G = torch.zeros(N, T, dtype=dt)
            g = torch.zeros(N, dtype=dt)
            bsum = torch.zeros(N, dtype=dt)
            for t in reversed(range(T)):
                g = c[:, t] + GAMMA * g
                bsum = L[:, t] + GAMMA * bsum
                G[:, t] = g - bsum
            A = (G - G.mean(0)) / (G.std(0) + 1e-8)
        loss = -(A * torch.stack(logp, 1)).sum() / (N * T)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
        opt.step()

    def water_fill(h, D):
        # Myopic-optimal: p_i = max(0, ln(h_i D_i / nu) / h_i), sum p = p_max, bisection on log nu.
        hp = h.clamp_min(0.0)
        w = hp * D
        active = w > 0
        logw = torch.where(active, w.clamp_min(TINY).log(), torch.full_like(w, -HUGE))
        hi = logw.max(dim=1, keepdim=True).values
        lo = hi - 60.0
        hs = hp.clamp_min(TINY)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            s = (torch.clamp(logw - mid, min=0.0) / hs).sum(dim=1, keepdim=True)
            big = s > PMAX
            lo = torch.where(big, mid, lo)
            hi = torch.where(big, hi, mid)
        p = torch.clamp(logw - 0.5 * (lo + hi), min=0.0) / hs
        tot = p.sum(dim=1, keepdim=True)
        return torch.where(tot > 0, p * PMAX / tot.clamp_min(TINY), torch.full_like(p, PMAX / M))

    def allocate(name, xo, ho):
        if name == "learned":
            return PMAX * torch.softmax(net(features(xo, ho)), dim=1)
        if name == "equal":
            return torch.full_like(xo, PMAX / M)
        if name == "control-aware":
            d = xo.abs()
            return d / d.sum(dim=1, keepdim=True) * PMAX
        return water_fill(ho, Md * xo * xo)

    def evaluate(names, E=2000, T=40):
        with torch.no_grad():
            for name in names:
                torch.manual_seed(7)  # common random numbers across policies
                x = torch.randn(E, M, dtype=dt)
                total = torch.zeros(E, dtype=dt)
                for t in range(T):
                    h, xo, ho = observe(x, E)
                    x, r = step(x, h, allocate(name, xo, ho), E)
                    total += r

    rows = []
    for T in (10, 40):
        s = timed(lambda: train_iteration(300, T), args.repeats, args.min_time)
        rows.append((f"torch train-iteration N=300 T={T}", s, 300 * T))
    four = ["learned", "equal", "control-aware", "myopic-optimal"]
    s = timed(lambda: evaluate(four), max(1, args.repeats // 2), args.min_time)
    rows.append(("torch evaluate 2000x40 four policies", s, 2000 * 40 * 4))
    s = timed(lambda: evaluate(four[1:]), max(1, args.repeats // 2), args.min_time)
    rows.append(("torch evaluate 2000x40 baselines", s, 2000 * 40 * 3))
    return rows


# ---------------------------------------------------------------------------------------------
# numpy: the baseline evaluation, the simulator alone
# ---------------------------------------------------------------------------------------------

def numpy_peer(args):
    rng = np.random.default_rng(7)
    a, b, K = plant_constants()
    Md = a ** 2 - (a - b * K) ** 2

    def water_fill(h, D):
        hp = np.maximum(h, 0.0)
        w = hp * D
        logw = np.where(w > 0, np.log(np.maximum(w, 1e-300)), -1e300)
        hi = logw.max(axis=1, keepdims=True)
        lo = hi - 60.0
        hs = np.maximum(hp, 1e-300)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            s = (np.maximum(logw - mid, 0.0) / hs).sum(axis=1, keepdims=True)
            big = s > PMAX
            lo = np.where(big, mid, lo)
            hi = np.where(big, hi, mid)
        p = np.maximum(logw - 0.5 * (lo + hi), 0.0) / hs
        tot = p.sum(axis=1, keepdims=True)
        return np.where(tot > 0, p * PMAX / np.maximum(tot, 1e-300), PMAX / M)

    def allocate(name, xo, ho):
        if name == "equal":
            return np.full_like(xo, PMAX / M)
        if name == "control-aware":
            d = np.abs(xo)
            return d / d.sum(axis=1, keepdims=True) * PMAX
        return water_fill(ho, Md * xo * xo)

    def evaluate(E=2000, T=40):
        for name in ("equal", "control-aware", "myopic-optimal"):
            x = rng.standard_normal((E, M))
            total = np.zeros(E)
            for t in range(T):
                h = rng.exponential(1.0, (E, M))
                xo = x + math.sqrt(VX) * rng.standard_normal((E, M))
                ho = h + math.sqrt(VH) * rng.standard_normal((E, M))
                p = allocate(name, xo, ho)
                ok = rng.random((E, M)) < -np.expm1(-h * p)
                u = np.where(ok, -K * x, 0.0)
                x = a * x + b * u + rng.standard_normal((E, M))
                total += (x * x).sum(axis=1)

    s = timed(evaluate, max(1, args.repeats // 2), args.min_time)
    return [("numpy evaluate 2000x40 baselines", s, 2000 * 40 * 3)]


def numpy_whole(args):
    """`--whole POLICIES`: one evaluation of the named baselines (equal, control-aware,
    myopic-optimal) on args.episodes x args.horizon with common random numbers (each step's draws
    made once and shared by the policies, as wcs simulate does), then exit: timed from outside as
    a whole process (interpreter start and numpy import included), like `wcs simulate`."""
    rng = np.random.default_rng(7)
    a, b, K = plant_constants()
    Md = a ** 2 - (a - b * K) ** 2
    names = args.whole.split(",")
    E, T = args.episodes, args.horizon

    def water_fill(h, D):  # numpy_peer's vectorised 60-step bisection
        hp = np.maximum(h, 0.0)
        w = hp * D
        logw = np.where(w > 0, np.log(np.maximum(w, 1e-300)), -1e300)
        hi = logw.max(axis=1, keepdims=True)
        lo = hi - 60.0
        hs = np.maximum(hp, 1e-300)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            s = (np.maximum(logw - mid, 0.0) / hs).sum(axis=1, keepdims=True)
            big = s > PMAX
            lo = np.where(big, mid, lo)
            hi = np.where(big, hi, mid)
        p = np.maximum(logw - 0.5 * (lo + hi), 0.0) / hs
        tot = p.sum(axis=1, keepdims=True)
        return np.where(tot > 0, p * PMAX / np.maximum(tot, 1e-300), PMAX / M)

    def allocate(name, xo, ho):
        if name == "equal":
            return np.full_like(xo, PMAX / M)
        if name == "control-aware":
            d = np.abs(xo)
            return d / d.sum(axis=1, keepdims=True) * PMAX
        return water_fill(ho, Md * xo * xo)

    x0 = rng.standard_normal((E, M))
    xs = [x0.copy() for _ in names]
    totals = [np.zeros(E) for _ in names]
    for t in range(T):
        h = rng.exponential(1.0, (E, M))
        nx = math.sqrt(VX) * rng.standard_normal((E, M))
        ho = h + math.sqrt(VH) * rng.standard_normal((E, M))
        u01 = rng.random((E, M))
        w = rng.standard_normal((E, M))
        for k, name in enumerate(names):
            x = xs[k]
            p = allocate(name, x + nx, ho)
            ok = u01 < -np.expm1(-h * p)
            u = np.where(ok, -K * x, 0.0)
            xs[k] = a * x + b * u + w
            totals[k] += (xs[k] * xs[k]).sum(axis=1)
    for name, tot in zip(names, totals):
        print(f"{name},mean cost {tot.mean():.6g}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--whole", help="comma-separated baselines: one evaluation with common random numbers, then exit")
    ap.add_argument("--episodes", type=int, default=20000)
    ap.add_argument("--horizon", type=int, default=40)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--min-time", type=float, default=1.0)
    ap.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    ap.add_argument("--skip-torch", action="store_true")
    args = ap.parse_args()
    if args.whole:
        numpy_whole(args)
        return
    rows = []
    if not args.skip_torch:
        rows += torch_peer(args)
    rows += numpy_peer(args)
    for name, s, n in rows:
        print(f"{name},{s:.6g},{n}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()

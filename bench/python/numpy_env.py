"""A vectorised NumPy implementation of the wcs environment for scalar linear plants, written
from the model's definition (docs/model.md), not from the C++ code: the peer of the Python
benchmark (bench/python/vector_env_bench.py) and the independent Monte Carlo of the Python tests.

Per plant i and environment e, at every step t:
  h ~ Exp(lambda_i), h_obs = h + v_h, x_obs = x + v_x (Gaussian observation noise);
  the packet arrives iff e1 < h p with e1 ~ Exp(1), i.e. with probability 1 - exp(-h p);
  u = u* - K (x - x*) when it arrives, u* when it is lost (the paper's loss action);
  x+ = x* + A (x - x*) + B (u - u*) + w, w ~ N(0, W); stage cost Q (x+ - x*)^2.
"""

import numpy as np


class NumpyScalarEnv:
    def __init__(self, scenario, num_envs, seed=0):
        plants = scenario.discretise()
        if any(p["n"] != 1 or p["q"] != 1 for p in plants):
            raise ValueError("NumpyScalarEnv: scalar plants only")
        if scenario.dynamics == "nonlinear":
            raise ValueError("NumpyScalarEnv: linear or linearised dynamics only")
        col = lambda key: np.array([float(np.asarray(p[key]).reshape(-1)[0]) for p in plants])
        self.a, self.b, self.k = col("A"), col("B"), col("K")
        self.x_star, self.u_star = col("x_star"), col("u_star")
        self.w_sd, self.s0_sd = np.sqrt(col("W")), np.sqrt(col("S0"))
        self.q, self.rate = col("Q"), col("fading_rate")
        self.sx = np.sqrt(scenario.state_observation_variance)
        self.sh = np.sqrt(scenario.fading_observation_variance)
        self.p_max = scenario.power_budget
        self.num_envs, self.m = int(num_envs), len(plants)
        self.rng = np.random.default_rng(seed)

    def reset(self):
        shape = (self.num_envs, self.m)
        self.x = self.x_star + self.s0_sd * self.rng.standard_normal(shape)
        return self._observe()

    def _observe(self):
        shape = (self.num_envs, self.m)
        self.h = self.rng.exponential(1.0 / self.rate, shape)
        h_obs = self.h + self.sh * self.rng.standard_normal(shape)
        x_obs = self.x + self.sx * self.rng.standard_normal(shape)
        return {"x": x_obs, "h": h_obs}

    def step(self, p):
        """Applies powers p (num_envs, m); returns (next observation, stage costs (num_envs,))."""
        shape = (self.num_envs, self.m)
        arrived = self.rng.exponential(1.0, shape) < self.h * p
        dx = self.x - self.x_star
        du = np.where(arrived, -self.k * dx, 0.0)
        dx = self.a * dx + self.b * du + self.w_sd * self.rng.standard_normal(shape)
        self.x = self.x_star + dx
        cost = (self.q * dx * dx).sum(axis=1)
        return self._observe(), cost


def control_aware(obs, p_max):
    """The paper's heuristic for scalar plants with Q = 1 and x* = 0: p_i proportional to |x_obs_i|."""
    d = np.abs(obs["x"])
    s = d.sum(axis=1, keepdims=True)
    m = d.shape[1]
    return np.where(s > 0, p_max * d / np.where(s > 0, s, 1.0), p_max / m)

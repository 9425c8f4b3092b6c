"""wcs: power allocation in wireless control systems, from Python.

The C++ core (the simulator on SUNDIALS CVODE, the channel, the policies, the learner) with
NumPy arrays in and out. See docs/python.md for every function and the array layouts.

    import wcs
    scenario = wcs.load_scenario("scenarios/paper-noisy.yaml", overrides={"power_budget": 4})
    env = wcs.VectorEnv(scenario, num_envs=1024, seed=1, threads=2)
    obs, infos = env.reset()
    obs, rewards, terminations, truncations, infos = env.step(env.action_space.sample())
    result = wcs.evaluate(scenario, policies={"mine": lambda obs: ...}, episodes=20000)
"""

from __future__ import annotations

import json
import math
import numbers
import os
import re

import numpy as np

from . import _core
from .spaces import Box, Dict, PowerBox

__version__ = _core.__version__

__all__ = [
    "InputError", "NumericalError", "Scenario", "Policy", "VectorEnv", "Box", "PowerBox", "Dict",
    "load_scenario", "make_policy", "load_policy", "policy_names", "evaluate", "simulate", "train",
    "BUILTIN_POLICIES", "__version__",
]

BUILTIN_POLICIES = ("equal", "control-aware", "myopic-optimal")

_KEY = re.compile(r"^[A-Za-z_][\w.\[\]-]*$")


class InputError(ValueError):
    """Bad input: a scenario file, an override, a policy file, an argument. The message is the
    command line's one line, "FILE:LINE: KEY: what was expected, what was found".

    Attributes (None where the message has none):
      file      the file the value was written in,
      line      its 1-based line,
      key       the key path ("plants[0].alpha"),
      override  the override it came from ("power_budget=-1") when it came from one.
    """

    def __init__(self, message, key_path=""):
        super().__init__(message)
        self.message = message
        self.file = self.line = self.key = self.override = None
        rest = message
        m = re.match(r"^--set (.+?): (.*)$", message, re.S)
        if m:
            self.override, rest = m.group(1), m.group(2)
        else:
            m = re.match(r"^(.+?):(\d+): (.*)$", message, re.S)
            if m:
                self.file, self.line, rest = m.group(1), int(m.group(2)), m.group(3)
            else:
                m = re.match(r"^([^:\s][^:]*\.(?:ya?ml|json)): (.*)$", message, re.S)
                if m:
                    self.file, rest = m.group(1), m.group(2)
        head, sep, _ = rest.partition(": ")
        if sep and _KEY.match(head):
            self.key = head
        elif key_path:
            self.key = key_path


class NumericalError(RuntimeError):
    """A computation failed for numerical reasons (a solver failure, non-finite values)."""


_core._register_errors(InputError, NumericalError)

Scenario = _core.Scenario


def _yaml(value):
    """A Python value as the YAML text of an override."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, np.generic):
        value = value.item()
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        v = float(value)
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, default=lambda o: o.item() if isinstance(o, np.generic) else o.tolist())
    raise TypeError(f"overrides: cannot write a {type(value).__name__} as YAML")


def load_scenario(path, overrides=None):
    """Loads and validates a scenario file and builds its model (linearisation, discretisation,
    LQR gains), composed exactly as the command line does: `base:` files first, then the
    overrides in order, as `--set KEY.PATH=VALUE`.

    overrides: a dict {"power_budget": 8, "plants[0].alpha": 1.5, "observation":
      {"state_variance": 0.1}} (values are written as YAML: numbers, booleans, None, lists,
      dicts; a str is YAML text, as on the command line), or a list of "KEY.PATH=VALUE" strings.
    Raises wcs.InputError with the command line's message for anything invalid.
    """
    items = []
    if overrides is None:
        pass
    elif isinstance(overrides, dict):
        items = [f"{k}={_yaml(v)}" for k, v in overrides.items()]
    elif isinstance(overrides, (list, tuple)):
        items = [str(o) for o in overrides]
    else:
        raise TypeError("overrides: expected a dict or a list of 'KEY.PATH=VALUE' strings")
    return _core.load_scenario(os.fspath(path), items)


def _scenario(scenario):
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return load_scenario(scenario)
    raise TypeError("scenario: expected a wcs.Scenario or a path")


class Policy:
    """An allocation policy of the library: a built-in baseline (make_policy), a trained one
    (train, load_policy) or one a C++ program registered.

    Called with an observation dict {"x": (N, n), "h": (N, m)} (and optionally the infos of the
    vector environment, for the step, the episodes and the seed), it returns the powers (N, m).
    With observation.fading_memory K > 0 the dict also holds "h_past", (N, K m), as VectorEnv's
    observations do.
    """

    def __init__(self, core):
        self._core = core

    @property
    def name(self):
        return self._core.name

    @property
    def trained(self):
        return self._core.trained

    def __call__(self, obs, infos=None):
        step, first, seed = 0, 0, 0
        if infos is not None:
            step = int(infos.get("step", 0))
            if "episode" in infos and len(infos["episode"]):
                first = int(infos["episode"][0])
            seed = int(infos.get("seed", 0))
        return self._core(obs["x"], obs["h"], step, first, seed, obs.get("h_past"))

    def save(self, path, iterations=0):
        """Writes a trained policy as policy.json (the format wcs evaluate --policy-file reads)."""
        self._core.save(os.fspath(path), int(iterations))

    @property
    def head(self):
        """A trained policy's head, "gaussian-softmax", "dirichlet" or "water-fill"; None for a built-in one."""
        return self._core.head

    @property
    def action(self):
        """A trained policy's action mode, "mean" (the default) or "sample"; None for a built-in one."""
        return self._core.action

    @property
    def action_std(self):
        """The std of sampled Gaussian-softmax logits (action "sample"), else None."""
        return self._core.action_std

    def with_action(self, mode, std=None):
        """A copy of this trained policy that returns its mean action (mode "mean") or draws of
        its head (mode "sample", as `wcs evaluate --action sample`): per episode e and step t from
        the policy stream of (seed, e, t), with the seed, step and episodes of the infos (or of
        wcs.evaluate). Gaussian-softmax logits use `std`, by default the exploration std the
        policy was trained with (policy.json "exploration_std"); Dirichlet draws need none."""
        return Policy(self._core.with_action(str(mode), None if std is None else float(std)))

    def __repr__(self):
        return f"wcs.Policy({self.name!r})"


def make_policy(scenario, name):
    """The registered policy `name` ("equal", "control-aware", "myopic-optimal", ...) for the
    scenario."""
    return Policy(_core.make_policy(_scenario(scenario), str(name)))


def load_policy(path, scenario, allow_other_scenario=False):
    """A policy.json written by `wcs train` (or Policy.save) for the scenario; raises
    wcs.InputError when it does not fit (another scenario, another shape)."""
    return Policy(_core.load_policy(os.fspath(path), _scenario(scenario), bool(allow_other_scenario)))


def policy_names():
    """Names of the registered policies."""
    return list(_core.policy_names())


def _entries(policies):
    if policies is None:
        return []
    if isinstance(policies, (str, Policy)) or callable(policies):
        policies = [policies]
    if isinstance(policies, dict):
        items = list(policies.items())
    else:
        items = []
        for p in policies:
            if isinstance(p, str):
                items.append((p, p))
            elif isinstance(p, Policy):
                items.append((p.name, p))
            else:
                raise TypeError("policies: give a callable as a dict entry {name: callable}")
    out = []
    for name, p in items:
        if not isinstance(name, str) or not name:
            raise TypeError("policies: names must be non-empty strings")
        out.append((name, p._core if isinstance(p, Policy) else p))
    return out


def _count(name, v):
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {v!r}")
    return int(v)


def evaluate(scenario, policies=None, episodes=None, seed=None, horizon=None, threads=1,
             baselines=BUILTIN_POLICIES, ratio_to="control-aware", trajectories=False, reference=None,
             interval="percentile", resamples=2000, level=0.95):
    """Evaluates policies on common random numbers, as `wcs evaluate` does: every policy runs the
    same episodes with the same draws.

    policies: {name: policy} where a policy is a registered name, a wcs.Policy, or a Python
      callable taking {"x": (N, n), "h": (N, m), "step": t, "episode": (N,)} and returning powers
      (N, m) (batched: one call per step and batch of episodes); or a list of names/wcs.Policy.
      The first is the one the others are compared with (win rates).
    baselines: registered policies appended after `policies` (those not already given).
    episodes, horizon, seed: default to the scenario's test episodes, test horizon and seed.

    reference, interval, resamples, level: the heavy-tail statistics, as the command line's
      --reference, --interval (percentile or bca), --resamples and --level (docs/statistics.md):
      bootstrap intervals of every mean, and the paired difference and ratio of means of every
      policy against the reference (default: control-aware when evaluated, else the first).

    Returns the statistics of `wcs evaluate --json` as a dict ("policies": one entry per policy
    with mean, std_error, median, the intervals, quantiles, the paired comparison with the
    reference, ratio to `ratio_to`, win rate of the first), plus "costs", "discounted_costs" and
    "diverged_episodes": {name: (episodes,) array}, and "trajectories" (episode 0 of each policy)
    when asked.
    """
    sc = _scenario(scenario)
    entries = _entries(policies)
    names = {n for n, _ in entries}
    for b in baselines or ():
        if b not in names:
            entries.append((b, b))
    return _core.evaluate(sc, entries, _count("episodes", episodes), _count("horizon", horizon),
                          _count("seed", seed), int(threads), str(ratio_to), bool(trajectories), False,
                          reference or "", str(interval), int(resamples), float(level))


def simulate(scenario, policies=("equal", "control-aware"), episodes=None, seed=None, horizon=None,
             threads=1, trajectories=False, reference=None, interval="percentile", resamples=2000, level=0.95):
    """Runs the closed loops under each policy on common random numbers, as `wcs simulate`
    does: the statistics of `wcs simulate --json` (the shape of evaluate's) with the arrays of
    evaluate() and no baselines; "trajectories" holds episode 0 of each policy (rows are steps: x
    has T + 1 rows, the others T)."""
    sc = _scenario(scenario)
    return _core.evaluate(sc, _entries(policies), _count("episodes", episodes), _count("horizon", horizon),
                          _count("seed", seed), int(threads), "", bool(trajectories), True,
                          reference or "", str(interval), int(resamples), float(level))


def train(scenario, iterations=None, episodes=None, threads=1, seed=None, preset="tuned", out=None,
          force=False, progress=None):
    """Trains a policy with the library's learner, as `wcs train` does: the scenario's `learner:`
    section over the preset ("tuned", the default, or "paper"), then `iterations` and `episodes`
    per iteration when given. Ctrl-C stops it (KeyboardInterrupt).

    out: a folder to write train.csv, policy.json, scenario.yaml and train-summary.json into
      (refused when it holds a run, unless force).
    progress: called after every iteration with a dict of that iteration's statistics.
    Returns {"policy": wcs.Policy, "history": {column: array per iteration}, "seconds",
    "episodes", "horizon", "seed", "learner_yaml"}.
    """
    sc = _scenario(scenario)
    result = _core.train(sc, _count("iterations", iterations), _count("episodes", episodes), int(threads),
                         _count("seed", seed), str(preset), "" if out is None else os.fspath(out), bool(force),
                         progress)
    result["policy"] = Policy(result["policy"])
    return result


class VectorEnv:
    """num_envs copies of the scenario's system stepped together, in the manner of Gymnasium's
    VectorEnv (same-step autoreset).

    Observations are dicts of float64 arrays: "x", the access point's observed states, shape
    (num_envs, n_total) with the plants' states in scenario order (Scenario.state_offsets), and "h",
    the observed fading, shape (num_envs, m). Actions are powers, shape (num_envs, m), >= 0 with
    every row summing to at most the power budget (a ValueError names the first row that does
    not). rewards are minus the stage cost of the state after the transition.

    Every episode truncates after `horizon` steps (default: the scenario's test horizon); then all
    environments restart at once and step() returns the new episodes' first observation, with the
    last one in infos["final_observation"] (and its truth in infos["final_info"]). Environment e
    runs the seed's episodes e, num_envs + e, 2 num_envs + e, ...: its first num_envs episodes are
    those of `wcs simulate` with the same seed, for any `threads`. An episode whose state diverges
    (beyond 1e100 or not finite) is terminated: terminations is True for it, its rewards are -inf,
    until the common restart.

    With observation.fading_memory K > 0 the observation also holds "h_past", shape (num_envs,
    K m): column j m + i is plant i's observed fading j + 1 steps before (before step j + 1 of an
    episode, the episode's first observation), as the library's policies see it.

    infos: "x" and "h", the true states and fading behind the observation; "success", the packet
    outcomes of the transition (1 = arrived, shape (num_envs, m)); "u", the inputs the plants
    applied (num_envs, input_dim); "episode", the global episode index of each environment;
    "step", the step of the observation; "seed".
    """

    metadata = {"autoreset_mode": "same-step"}

    def __init__(self, scenario, num_envs, seed=None, horizon=None, threads=1):
        sc = _scenario(scenario)
        self.scenario = sc
        self._core = _core.VectorEnvCore(sc, _count("num_envs", num_envs), _count("seed", seed),
                                         _count("horizon", horizon), _count("threads", threads))
        self.num_envs = self._core.num_envs
        self.horizon = self._core.horizon
        n, m = sc.state_dim, sc.m
        h_low = 0.0 if sc.fading_observation_variance == 0 else -np.inf
        self._memory = sc.fading_memory
        single = {"x": Box(-np.inf, np.inf, (n,)), "h": Box(h_low, np.inf, (m,))}
        batch = {"x": Box(-np.inf, np.inf, (self.num_envs, n)), "h": Box(h_low, np.inf, (self.num_envs, m))}
        if self._memory:
            single["h_past"] = Box(h_low, np.inf, (self._memory * m,))
            batch["h_past"] = Box(h_low, np.inf, (self.num_envs, self._memory * m))
        self.single_observation_space = Dict(single)
        self.observation_space = Dict(batch)
        self._h_past = None
        self.single_action_space = PowerBox(sc.power_budget, (m,))
        self.action_space = PowerBox(sc.power_budget, (self.num_envs, m))
        self.closed = False

    @property
    def seed(self):
        return self._core.seed

    def reset(self, seed=None, options=None):
        """Starts num_envs new episodes: with `seed`, episodes 0..num_envs-1 of that seed;
        without, the next num_envs episodes of the current seed. Returns (obs, infos)."""
        if options:
            raise ValueError("reset: options are not supported (got %r)" % (options,))
        x_obs, h_obs, x, h, episode, used_seed = self._core.reset(_count("seed", seed))
        return self._observation(x_obs, h_obs, True), {"x": x, "h": h, "episode": episode, "step": 0, "seed": used_seed}

    def _observation(self, x_obs, h_obs, first):
        obs = {"x": x_obs, "h": h_obs}
        if self._memory:
            # The fading memory of rl::Environment: the earlier observations move one block
            # back; an episode's first observation fills every block.
            if first:
                self._h_past = np.tile(h_obs, (1, self._memory))
            else:
                self._h_past = np.concatenate([self._h_last, self._h_past[:, :-h_obs.shape[1]]], axis=1)
            self._h_last = h_obs.copy()
            obs["h_past"] = self._h_past.copy()
        return obs

    def step(self, actions):
        """Applies the powers and advances one sample period. Returns (obs, rewards,
        terminations, truncations, infos)."""
        (x_obs, h_obs, rewards, terminated, truncated, x, h, success, u, episode,
         final, step, seed) = self._core.step(actions)
        infos = {"x": x, "h": h, "success": success, "u": u, "episode": episode, "step": step, "seed": seed}
        if final[0] is not None:
            infos["final_observation"] = {"x": final[0], "h": final[1]}
            infos["final_info"] = {"x": final[2], "h": final[3], "episode": episode - self.num_envs}
            infos["_final_observation"] = truncated.copy()
            if self._memory:
                infos["final_observation"]["h_past"] = np.concatenate(
                    [self._h_last, self._h_past[:, :-h_obs.shape[1]]], axis=1)
        return self._observation(x_obs, h_obs, final[0] is not None), rewards, terminated, truncated, infos

    def close(self):
        self.closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return f"wcs.VectorEnv({self.scenario.name!r}, num_envs={self.num_envs}, horizon={self.horizon})"

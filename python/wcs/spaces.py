"""Spaces in the manner of Gymnasium's (``gymnasium.spaces``), without depending on it.

``Box`` is a box of real numbers, ``PowerBox`` the set of power allocations (non-negative powers
summing to at most a budget: a Box with one more constraint), ``Dict`` a dict of spaces. Each has
``shape``, ``dtype``, ``sample()``, ``contains(x)`` and ``seed(s)``; boxes also ``low`` and
``high``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Box", "PowerBox", "Dict"]


class Box:
    """The box ``low <= x <= high`` of arrays of ``shape`` (bounds may be infinite).

    ``sample()`` draws as Gymnasium does: uniformly where both bounds are finite, from a normal
    distribution where neither is, and from a shifted exponential where one is.
    """

    def __init__(self, low, high, shape, dtype=np.float64, seed=None):
        self.shape = tuple(int(s) for s in shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must not exceed high")
        self.np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        self.np_random = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        lo, hi = self.low, self.high
        out = np.empty(self.shape, dtype=np.float64)
        both = np.isfinite(lo) & np.isfinite(hi)
        none = ~np.isfinite(lo) & ~np.isfinite(hi)
        lower = np.isfinite(lo) & ~np.isfinite(hi)
        upper = ~np.isfinite(lo) & np.isfinite(hi)
        rng = self.np_random
        out[both] = rng.uniform(lo[both], hi[both])
        out[none] = rng.normal(size=int(none.sum()))
        out[lower] = lo[lower] + rng.exponential(size=int(lower.sum()))
        out[upper] = hi[upper] - rng.exponential(size=int(upper.sum()))
        return out.astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return bool(x.shape == self.shape and np.all(x >= self.low) and np.all(x <= self.high))

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class PowerBox(Box):
    """Power allocations of m plants: ``p >= 0`` with every row (the last axis) summing to at
    most ``budget``. ``low`` is 0 and ``high`` the budget, as for a Box; ``sample()`` draws
    uniformly from the allocations (a flat Dirichlet over m + 1 parts, the last one unused power).
    """

    def __init__(self, budget, shape, dtype=np.float64, seed=None):
        super().__init__(0.0, budget, shape, dtype, seed)
        self.budget = float(budget)

    def sample(self):
        m = self.shape[-1]
        rows = int(np.prod(self.shape[:-1], dtype=np.int64))
        parts = self.np_random.dirichlet(np.ones(m + 1), size=rows)[:, :m] * self.budget
        return parts.reshape(self.shape).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return bool(super().contains(x) and np.all(x.sum(axis=-1) <= self.budget * (1 + 1e-9)))

    def __repr__(self):
        return f"PowerBox(budget={self.budget}, shape={self.shape}, {self.dtype})"


class Dict:
    """A dict of spaces; ``sample()`` samples each."""

    def __init__(self, spaces, seed=None):
        self.spaces = dict(spaces)
        self.shape = None
        self.dtype = None
        if seed is not None:
            self.seed(seed)

    def seed(self, seed=None):
        rng = np.random.default_rng(seed)
        for i, space in enumerate(self.spaces.values()):
            space.seed(None if seed is None else int(rng.integers(2**63)) + i)
        return [seed]

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(
            s.contains(x[k]) for k, s in self.spaces.items())

    def __contains__(self, x):
        return self.contains(x)

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k!r}: {s!r}" for k, s in self.spaces.items()) + ")"

"""Observation and action spaces described by shape and bounds.

Gymnasium is not a dependency: these classes carry what ``gymnasium.spaces`` needs, and
``to_gymnasium()`` builds the Gymnasium space where it is installed.
"""

import numpy as np


class Box:
    """A box in R^shape: ``low <= x <= high`` elementwise (float64)."""

    def __init__(self, low, high, shape=None, dtype=np.float64):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.shape = tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def sample(self, rng=None):
        """A uniform sample (bounded dimensions; unbounded ones drawn from N(0, 1))."""
        rng = rng if rng is not None else np.random.default_rng()
        bounded = np.isfinite(self.low) & np.isfinite(self.high)
        out = rng.standard_normal(self.shape)
        out[bounded] = rng.uniform(self.low[bounded], self.high[bounded])
        return out.astype(self.dtype)

    def to_gymnasium(self):
        import gymnasium

        return gymnasium.spaces.Box(self.low, self.high, self.shape, self.dtype)

    def __repr__(self):
        return f"Box(shape={self.shape})"


class Discrete:
    """The integers 0 .. n - 1."""

    def __init__(self, n):
        self.n = int(n)
        self.shape = ()

    def contains(self, x):
        try:
            return 0 <= int(x) < self.n and int(x) == x
        except (TypeError, ValueError):
            return False

    def sample(self, rng=None):
        rng = rng if rng is not None else np.random.default_rng()
        return int(rng.integers(self.n))

    def to_gymnasium(self):
        import gymnasium

        return gymnasium.spaces.Discrete(self.n)

    def __repr__(self):
        return f"Discrete({self.n})"


class Dict:
    """Named sub-spaces; a sample is a dict."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def contains(self, x):
        return set(x) == set(self.spaces) and all(s.contains(x[k]) for k, s in self.spaces.items())

    def sample(self, rng=None):
        rng = rng if rng is not None else np.random.default_rng()
        return {k: s.sample(rng) for k, s in self.spaces.items()}

    def to_gymnasium(self):
        import gymnasium

        return gymnasium.spaces.Dict({k: s.to_gymnasium() for k, s in self.spaces.items()})

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {s!r}" for k, s in self.spaces.items()) + ")"

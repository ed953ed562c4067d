"""Gymnasium's Box space, written from its documented contract: shape, low, high, dtype,
sample(), seed(), contains(). Sampling uses NumPy's Generator; a space never seeded samples as
if seeded with 0, so that a script without seeds still repeats itself."""
import numpy as np


class Box:
    """A box in R^n: ``low <= x <= high`` elementwise, of a given shape and dtype."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.shape(low)
        self.shape = tuple(int(d) for d in shape)
        self.low = np.full(self.shape, low, dtype=self.dtype) if np.isscalar(low) else np.asarray(low, self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype) if np.isscalar(high) else np.asarray(high, self.dtype)
        if self.low.shape != self.shape or self.high.shape != self.shape:
            raise ValueError(f"Box: low {self.low.shape} and high {self.high.shape} must have shape {self.shape}")
        self.seed(seed)

    def seed(self, seed=None):
        """Seeds sample(); returns ``[seed]`` as Gymnasium does."""
        self._np_random = np.random.default_rng(0 if seed is None else seed)
        return [seed]

    @property
    def np_random(self):
        return self._np_random

    def is_bounded(self, manner="both"):
        below = bool(np.all(np.isfinite(self.low)))
        above = bool(np.all(np.isfinite(self.high)))
        return {"both": below and above, "below": below, "above": above}[manner]

    def sample(self):
        """Uniform within finite bounds; normal where unbounded both ways, exponential from a
        single finite bound (Gymnasium's rule)."""
        low, high = self.low.astype(np.float64), self.high.astype(np.float64)
        rng = self._np_random
        out = np.empty(self.shape, dtype=np.float64)
        bounded = np.isfinite(low) & np.isfinite(high)
        unbounded = ~np.isfinite(low) & ~np.isfinite(high)
        low_only = np.isfinite(low) & ~np.isfinite(high)
        high_only = ~np.isfinite(low) & np.isfinite(high)
        out[bounded] = rng.uniform(low[bounded], high[bounded])
        out[unbounded] = rng.normal(size=int(unbounded.sum()))
        out[low_only] = low[low_only] + rng.exponential(size=int(low_only.sum()))
        out[high_only] = high[high_only] - rng.exponential(size=int(high_only.sum()))
        return np.clip(out, low, high).astype(self.dtype)

    def contains(self, x):
        if not isinstance(x, np.ndarray):
            # A list or tuple is cast to the space's dtype, as Gymnasium's Box does.
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(
            x.shape == self.shape
            and np.can_cast(x.dtype, self.dtype)
            and np.all(x >= self.low)
            and np.all(x <= self.high)
        )

    def __contains__(self, x):
        return self.contains(x)

    def __eq__(self, other):
        return (
            isinstance(other, Box)
            and self.shape == other.shape
            and self.dtype == other.dtype
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )

    def __repr__(self):
        low = self.low.flat[0] if self.low.size and np.all(self.low == self.low.flat[0]) else self.low
        high = self.high.flat[0] if self.high.size and np.all(self.high == self.high.flat[0]) else self.high
        return f"Box({low}, {high}, {self.shape}, {self.dtype})"

"""Observation and action spaces with gymnasium 1.0's behaviour, without gymnasium.

``Box``, ``Discrete`` and ``MultiDiscrete`` answer ``shape``, ``dtype``,
``low``/``high``, ``n``/``nvec``, ``contains`` (and ``in``), ``sample`` and
``seed`` the way gymnasium 1.0's classes of the same names do, so code
written against gymnasium's spaces runs on msp's. Sampling draws from a numpy
``Generator`` (PCG64 over a ``SeedSequence``, as gymnasium's
``seeding.np_random``), seeded by ``space.seed(n)``, by ``seed=`` at
construction, or by the environment's ``reset(seed=n)`` (docs/python.md,
"Seeding").
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["Space", "Box", "Discrete", "MultiDiscrete", "np_random", "batch_space"]


def np_random(seed: int | None = None) -> tuple[np.random.Generator, int]:
    """A numpy Generator and the entropy it was seeded from (gymnasium's ``seeding.np_random``).

    ``seed`` is None (fresh entropy) or a non-negative int; anything else is
    a ValueError or TypeError.
    """
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise TypeError(f"seed must be None or a non-negative integer, got {type(seed).__name__}")
        seed = int(seed)
        if seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed}")
    seq = np.random.SeedSequence(seed)
    return np.random.Generator(np.random.PCG64(seq)), int(seq.entropy)


class Space:
    """The base class: a shape, a dtype and a lazily seeded numpy Generator."""

    def __init__(self, shape: tuple[int, ...] | None, dtype: Any, seed: int | np.random.Generator | None = None):
        self._shape = None if shape is None else tuple(int(d) for d in shape)
        self.dtype = None if dtype is None else np.dtype(dtype)
        self._np_random: np.random.Generator | None = None
        if seed is not None:
            if isinstance(seed, np.random.Generator):
                self._np_random = seed
            else:
                self.seed(seed)

    @property
    def shape(self) -> tuple[int, ...] | None:
        """The shape of one element."""
        return self._shape

    @property
    def np_random(self) -> np.random.Generator:
        """The Generator ``sample`` draws from; seeded from entropy on first use."""
        if self._np_random is None:
            self.seed()
        return self._np_random  # type: ignore[return-value]

    def seed(self, seed: int | None = None) -> int:
        """Reseeds the Generator; returns the seed used (fresh entropy for None)."""
        self._np_random, used = np_random(seed)
        return used

    def sample(self, mask: Any = None, probability: Any = None) -> Any:
        """A random element."""
        raise NotImplementedError

    def contains(self, x: Any) -> bool:
        """Whether ``x`` is an element of the space."""
        raise NotImplementedError

    def __contains__(self, x: Any) -> bool:
        return self.contains(x)

    @staticmethod
    def _no_mask(name: str, mask: Any, probability: Any) -> None:
        if mask is not None or probability is not None:
            raise ValueError(f"{name}.sample: masks and probabilities are not supported by msp's spaces")


class Box(Space):
    """A box in R^n (or Z^n for an integer dtype): ``low <= x <= high`` elementwise.

    ``low`` and ``high`` are scalars or arrays; ``shape`` defaults to theirs.
    Infinite bounds sample from exponential or normal tails, as gymnasium's
    Box does; integer boxes sample integers in ``[low, high]``.
    """

    def __init__(self, low: Any, high: Any, shape: Sequence[int] | None = None, dtype: Any = np.float32,
                 seed: int | np.random.Generator | None = None):
        if dtype is None:
            raise ValueError("Box dtype must be given, not None")
        dt = np.dtype(dtype)
        if dt.kind not in ("i", "u", "f", "b"):
            raise ValueError(f"Box dtype must be an integer, floating or bool dtype, got {dt}")
        if shape is not None:
            shape = tuple(int(d) for d in shape)
        elif isinstance(low, np.ndarray):
            shape = low.shape
        elif isinstance(high, np.ndarray):
            shape = high.shape
        else:
            shape = (1,)
        lo = np.broadcast_to(np.asarray(low, dtype=np.float64), shape)
        hi = np.broadcast_to(np.asarray(high, dtype=np.float64), shape)
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise ValueError("Box bounds must not be NaN")
        self.bounded_below = -np.inf < lo
        self.bounded_above = hi < np.inf
        if dt.kind in ("i", "u", "b"):
            info = np.iinfo(dt) if dt.kind != "b" else None
            lo = np.where(np.isneginf(lo), info.min if info else 0, lo)
            hi = np.where(np.isposinf(hi), info.max if info else 1, hi)
        self.low = np.array(lo, dtype=dt)
        self.high = np.array(hi, dtype=dt)
        if np.any(self.low > self.high):
            raise ValueError(f"Box low must not exceed high: low={self.low}, high={self.high}")
        super().__init__(shape, dt, seed)

    @property
    def shape(self) -> tuple[int, ...]:
        return self._shape  # type: ignore[return-value]

    def is_bounded(self, manner: str = "both") -> bool:
        """Whether every entry is bounded ``"below"``, ``"above"`` or on ``"both"`` sides."""
        below = bool(np.all(self.bounded_below))
        above = bool(np.all(self.bounded_above))
        if manner == "both":
            return below and above
        if manner == "below":
            return below
        if manner == "above":
            return above
        raise ValueError(f"manner must be 'below', 'above' or 'both', got {manner!r}")

    def sample(self, mask: Any = None, probability: Any = None) -> np.ndarray:
        """Uniform on bounded entries, shifted exponentials on half-bounded, normal on unbounded."""
        self._no_mask("Box", mask, probability)
        high = self.high.astype(np.float64) if self.dtype.kind == "f" else self.high.astype(np.int64) + 1
        low = self.low.astype(np.float64)
        out = np.empty(self.shape)
        unbounded = ~self.bounded_below & ~self.bounded_above
        upper_only = ~self.bounded_below & self.bounded_above
        lower_only = self.bounded_below & ~self.bounded_above
        bounded = self.bounded_below & self.bounded_above
        rng = self.np_random
        out[unbounded] = rng.normal(size=unbounded[unbounded].shape)
        out[lower_only] = rng.exponential(size=lower_only[lower_only].shape) + low[lower_only]
        out[upper_only] = -rng.exponential(size=upper_only[upper_only].shape) + high[upper_only]
        out[bounded] = rng.uniform(low=low[bounded], high=high[bounded], size=bounded[bounded].shape)
        if self.dtype.kind in ("i", "u", "b"):
            out = np.floor(out)
            out = np.clip(out, self.low, self.high)
        return out.astype(self.dtype)

    def contains(self, x: Any) -> bool:
        """An array that casts safely to ``dtype``, of ``shape``, inside the bounds."""
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self.shape and np.all(x >= self.low)
                    and np.all(x <= self.high))

    def __repr__(self) -> str:
        def short(a: np.ndarray) -> str:
            return str(a.flat[0]) if a.size > 0 and np.all(a == a.flat[0]) else str(a)
        return f"Box({short(self.low)}, {short(self.high)}, {self.shape}, {self.dtype})"

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

    __hash__ = None  # type: ignore[assignment]


class Discrete(Space):
    """The integers ``start, ..., start + n - 1``; elements are numpy int64 scalars."""

    def __init__(self, n: int, seed: int | np.random.Generator | None = None, start: int = 0):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
            raise ValueError(f"Discrete n must be a positive integer, got {n!r}")
        if isinstance(start, bool) or not isinstance(start, (int, np.integer)):
            raise ValueError(f"Discrete start must be an integer, got {start!r}")
        self.n = np.int64(n)
        self.start = np.int64(start)
        super().__init__((), np.int64, seed)

    def sample(self, mask: Any = None, probability: Any = None) -> np.int64:
        """A uniform element (``start + np_random.integers(n)``)."""
        self._no_mask("Discrete", mask, probability)
        return np.int64(self.start + self.np_random.integers(self.n))

    def contains(self, x: Any) -> bool:
        """A Python int, or a numpy integer scalar or 0-d integer array, in range."""
        if isinstance(x, int):
            value = np.int64(x)
        elif isinstance(x, (np.generic, np.ndarray)) and np.issubdtype(x.dtype, np.integer) and x.shape == ():
            value = np.int64(x)
        else:
            return False
        return bool(self.start <= value < self.start + self.n)

    def __repr__(self) -> str:
        return f"Discrete({self.n})" if self.start == 0 else f"Discrete({self.n}, start={self.start})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Discrete) and self.n == other.n and self.start == other.start

    __hash__ = None  # type: ignore[assignment]


class MultiDiscrete(Space):
    """Independent discrete entries: entry i lies in ``start[i], ..., start[i] + nvec[i] - 1``.

    The batched action space of a vector environment of Discrete actions.
    """

    def __init__(self, nvec: Any, dtype: Any = np.int64, seed: int | np.random.Generator | None = None,
                 start: Any = None):
        dt = np.dtype(dtype)
        self.nvec = np.array(nvec, dtype=dt, copy=True)
        self.start = (np.array(start, dtype=dt, copy=True) if start is not None
                      else np.zeros(self.nvec.shape, dtype=dt))
        if self.start.shape != self.nvec.shape:
            raise ValueError(f"MultiDiscrete start shape {self.start.shape} differs from nvec's {self.nvec.shape}")
        if not np.all(self.nvec > 0):
            raise ValueError("MultiDiscrete nvec must be positive")
        super().__init__(self.nvec.shape, dt, seed)

    @property
    def shape(self) -> tuple[int, ...]:
        return self._shape  # type: ignore[return-value]

    def sample(self, mask: Any = None, probability: Any = None) -> np.ndarray:
        """Each entry uniform in its range."""
        self._no_mask("MultiDiscrete", mask, probability)
        return (self.np_random.random(self.nvec.shape) * self.nvec).astype(self.dtype) + self.start

    def contains(self, x: Any) -> bool:
        """An array (or sequence) of ``shape`` with every entry in its range."""
        if isinstance(x, Sequence):
            x = np.array(x)
        return bool(isinstance(x, np.ndarray) and x.shape == self.shape and x.dtype != object
                    and np.all(self.start <= x) and np.all(x - self.start < self.nvec))

    def __repr__(self) -> str:
        if np.any(self.start != 0):
            return f"MultiDiscrete({self.nvec}, start={self.start})"
        return f"MultiDiscrete({self.nvec})"

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, MultiDiscrete) and self.dtype == other.dtype and self.shape == other.shape
                and np.all(self.nvec == other.nvec) and np.all(self.start == other.start))

    __hash__ = None  # type: ignore[assignment]


def batch_space(space: Space, n: int) -> Space:
    """The space of ``n`` stacked elements of ``space`` (gymnasium's ``vector.utils.batch_space``).

    A Box gains a leading axis of length ``n``; a Discrete becomes a
    MultiDiscrete of ``n`` entries. The batched space starts from a copy of
    ``space``'s Generator.
    """
    rng = copy.deepcopy(space.np_random)
    if isinstance(space, Box):
        low = np.repeat(space.low[np.newaxis], n, axis=0)
        high = np.repeat(space.high[np.newaxis], n, axis=0)
        batched = Box(low=low, high=high, dtype=space.dtype, seed=rng)
        # Keep infinite bounds infinite (Box(low=array) would see the finite casts of integer dtypes).
        batched.bounded_below = np.repeat(space.bounded_below[np.newaxis], n, axis=0)
        batched.bounded_above = np.repeat(space.bounded_above[np.newaxis], n, axis=0)
        return batched
    if isinstance(space, Discrete):
        return MultiDiscrete(np.full((n,), space.n, dtype=space.dtype), dtype=space.dtype, seed=rng,
                             start=np.full((n,), space.start, dtype=space.dtype))
    raise TypeError(f"batch_space: {type(space).__name__} is not supported")

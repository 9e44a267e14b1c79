"""Vector environments with gymnasium 1.0's conventions (docs/python.md, "Vector environments").

``msp.vector.make(name, num_envs, seed=..., num_threads=..., autoreset_mode=...)``
steps ``num_envs`` copies of one environment in one C++ call: the actions
are checked and copied, the GIL is released, the environments are split
over ``num_threads`` threads, and the results are written into numpy arrays
allocated once. Environment ``i`` is seeded ``seed + i``, so a vector run
equals ``num_envs`` scalar runs (``msp.make(name).reset(seed=seed + i)``).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from msp import _msp
from msp.envs import EnvSpec, _observation_space, _option_strings, _resolve
from msp.spaces import Discrete, batch_space, np_random

__all__ = ["VectorEnv", "make", "AUTORESET_MODES"]

AUTORESET_MODES = ("next_step", "same_step")
"""``next_step``: gymnasium 1.0's SyncVectorEnv (an ended environment is reset by the next step, which ignores
its action and returns reward 0 and False flags). ``same_step``: gymnasium 1.1's AutoresetMode.SAME_STEP (reset
within the step that ended the episode; the final observation goes to ``infos["final_obs"]``)."""

# gymnasium.vector.AutoresetMode's values, for callers that pass the enum itself.
_ENUM_VALUES = {"NextStep": "next_step", "SameStep": "same_step"}


def _autoreset_mode(mode: Any) -> str:
    value = getattr(mode, "value", mode)
    value = _ENUM_VALUES.get(value, value)
    if value not in AUTORESET_MODES:
        raise ValueError(f"autoreset_mode must be one of {AUTORESET_MODES}, got {mode!r}")
    return value


class VectorEnv:
    """``num_envs`` msp environments stepped together (gymnasium 1.0's ``VectorEnv`` interface).

    ``reset(*, seed=None, options=None) -> (obs, infos)`` and
    ``step(actions) -> (obs, rewards, terminated, truncated, infos)`` with a
    leading axis of ``num_envs``; ``single_observation_space`` /
    ``single_action_space`` and the batched ``observation_space`` (a Box)
    / ``action_space`` (a MultiDiscrete); ``infos`` a dict of arrays with
    ``_key`` masks (empty in next-step mode; ``final_obs`` / ``final_info``
    in same-step mode). Arrays are fresh copies unless ``copy=False``, in
    which case they are the environment's own buffers, overwritten by the
    next call.
    """

    def __init__(self, name: str, num_envs: int, *, seed: int | None = None, num_threads: int = 1,
                 autoreset_mode: Any = "next_step", copy: bool = True, **options: Any):
        msp_name, opts, obs_mode = _resolve(name, options)
        if msp_name not in _msp.env_names():
            raise _msp.InvalidOption(f"unknown environment {name!r}")
        for label, value in (("num_envs", num_envs), ("num_threads", num_threads)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{label} must be a positive integer, got {value!r}")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self._core = _msp.VectorCore(msp_name, _option_strings(opts), int(num_envs), int(num_threads),
                                     self.autoreset_mode, obs_mode)
        facts = self._core._info()
        cap = facts["max_steps"]
        self.spec = EnvSpec(name, msp_name, dict(opts), cap if cap > 0 else None)
        self.num_envs = int(num_envs)
        self.copy = bool(copy)
        self.metadata = {"autoreset_mode": self.autoreset_mode, "render_modes": []}
        self.render_mode = None
        self.single_observation_space = _observation_space(facts)
        self.single_action_space = Discrete(facts["num_actions"])
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.action_names = list(facts["action_names"])
        if seed is not None:
            seed = _check_seed(seed)
        self._first_seed = seed
        self._np_random: np.random.Generator | None = None

    @property
    def num_threads(self) -> int:
        """The threads one step runs on (at most num_envs)."""
        return self._core.num_threads

    @property
    def closed(self) -> bool:
        return self._core.closed

    @property
    def unwrapped(self) -> VectorEnv:
        return self

    @property
    def np_random(self) -> np.random.Generator:
        """A numpy Generator for the caller's own draws, seeded by ``reset(seed=)``."""
        if self._np_random is None:
            self._np_random, _ = np_random()
        return self._np_random

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Resets every environment: ``(obs, {})``.

        ``seed``: an int s seeds environment i with s + i; a list gives each
        its own (None keeps that one's stream); None keeps every stream (the
        first reset uses ``make``'s ``seed``, else entropy). ``options``
        must be None or empty.
        """
        if options:
            raise _msp.InvalidOption(f"{self.spec.id}: reset() takes no options, got {sorted(options)}")
        if seed is None and self._first_seed is not None:
            seed, self._first_seed = self._first_seed, None
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            base = _check_seed(seed)
            seeds = [base + i for i in range(self.num_envs)]
            self._np_random, _ = np_random(base)
            for space in (self.action_space, self.observation_space, self.single_action_space,
                          self.single_observation_space):
                space.seed(base)
        else:
            seeds = [None if s is None else _check_seed(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} environments")
        self._first_seed = None
        obs = self._core._reset(seeds)
        return (obs.copy() if self.copy else obs), {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Steps every environment with ``actions`` (num_envs integers)."""
        obs, rewards, terminated, truncated, ended = self._core._step(actions, self.copy)
        if not ended:
            return obs, rewards, terminated, truncated, {}
        # same-step: gymnasium's final_obs (an object array, None where no episode ended) and final_info
        mask = self._core._final_mask().copy()
        final_obs = self._core._final_obs()
        finals = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(mask):
            finals[i] = final_obs[i].copy()
        infos = {"final_obs": finals, "_final_obs": mask, "final_info": {}, "_final_info": mask.copy()}
        return obs, rewards, terminated, truncated, infos

    def close(self) -> None:
        """Stops the threads and frees the environments; a second close does nothing."""
        self._core._close()

    def __enter__(self) -> VectorEnv:
        return self

    def __exit__(self, *exc: Any) -> bool:
        self.close()
        return False

    def __repr__(self) -> str:
        return f"<msp.vector.VectorEnv {self.spec.id}, num_envs={self.num_envs}>"


def _check_seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be None or a non-negative integer, got {type(seed).__name__}")
    seed = int(seed)
    if seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed}")
    return seed


def make(name: str, num_envs: int = 1, *, seed: int | None = None, num_threads: int = 1,
         autoreset_mode: Any = "next_step", copy: bool = True, **options: Any) -> VectorEnv:
    """``num_envs`` copies of ``msp.make(name, **options)`` as one vector environment.

    ``seed``: environment i starts from ``seed + i`` at the first reset.
    ``num_threads``: threads per step (1 steps on the calling thread alone).
    ``autoreset_mode``: "next_step" (default, gymnasium 1.0) or "same_step".
    ``obs_mode="sparse"`` gives MazeBase's index form.
    """
    return VectorEnv(name, num_envs, seed=seed, num_threads=num_threads, autoreset_mode=autoreset_mode, copy=copy,
                     **options)

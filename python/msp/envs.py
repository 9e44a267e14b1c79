"""msp's environments with gymnasium 1.0's interface (docs/python.md).

``msp.make(name, **options)`` builds one environment: a gym id
("Acrobot-v1", "CartPole-v0", "CartPole-v1", "MountainCar-v0") or a name of
``msp env list`` ("acrobot", "cartpole", "mountaincar", "mazebase-lightkey"),
with that environment's options as keywords. The environment is msp's C++
one (envs/), bit for bit the gym 0.10.5 and Python MazeBase originals.
"""

from __future__ import annotations

import dataclasses
import json
import operator
from typing import Any

import numpy as np

from msp import _msp
from msp.spaces import Box, Discrete, np_random

__all__ = ["Env", "ClassicControlEnv", "MazeBaseEnv", "EnvSpec", "make", "env_ids", "describe"]


@dataclasses.dataclass(frozen=True)
class EnvSpec:
    """What ``make`` was asked for: the id, msp's environment and its options."""

    id: str
    """The name given to ``make`` (a gym id or an msp name)."""
    msp_name: str
    """The environment of ``msp env list`` it builds."""
    kwargs: dict[str, Any]
    """The options, gym defaults included (e.g. max_steps=200 for CartPole-v0)."""
    max_episode_steps: int | None
    """The step cap (gymnasium's TimeLimit), None for none."""


# gym ids with their msp environment and the options that make it that id
# (gym 0.10.5's registrations: TimeLimit max_episode_steps).
_GYM_IDS: dict[str, tuple[str, dict[str, Any]]] = {
    "Acrobot-v1": ("acrobot", {"max_steps": 500}),
    "CartPole-v0": ("cartpole", {"max_steps": 200}),
    "CartPole-v1": ("cartpole", {"max_steps": 500}),
    "MountainCar-v0": ("mountaincar", {"max_steps": 200}),
}


def env_ids() -> list[str]:
    """Every name ``make`` accepts: the gym ids, then msp's own names."""
    return list(_GYM_IDS) + list(_msp.env_names())


def describe(name: str) -> dict[str, str]:
    """The description and the options summary of ``msp env list`` for a name or gym id."""
    msp_name = _GYM_IDS[name][0] if name in _GYM_IDS else name
    return {"name": msp_name, "description": _msp.env_description(msp_name),
            "options": _msp.env_options_help(msp_name)}


def _option_string(key: str, value: Any) -> str:
    """An option value as msp's option parser reads it (docs/python.md, "Options")."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, str):
        return value
    raise TypeError(f"option {key}: expected a bool, int, float or str, got {type(value).__name__}")


def _resolve(name: str, options: dict[str, Any]) -> tuple[str, dict[str, Any], str]:
    """(msp name, options with the gym id's defaults, obs_mode) for ``make``'s arguments."""
    if not isinstance(name, str):
        raise TypeError(f"the environment name must be a str, got {type(name).__name__}")
    options = dict(options)
    obs_mode = options.pop("obs_mode", "dense")
    if not isinstance(obs_mode, str):
        raise TypeError(f"obs_mode must be 'dense' or 'sparse', got {type(obs_mode).__name__}")
    if "max_episode_steps" in options:  # gymnasium.make's keyword for the step cap
        if "max_steps" in options:
            raise _msp.InvalidOption("give max_steps or max_episode_steps, not both")
        cap = options.pop("max_episode_steps")
        options["max_steps"] = 0 if cap is None else cap
    if name in _GYM_IDS:
        msp_name, defaults = _GYM_IDS[name]
        options = {**defaults, **options}
    else:
        msp_name = name
    return msp_name, options, obs_mode


def _option_strings(options: dict[str, Any]) -> dict[str, str]:
    return {str(k): _option_string(str(k), v) for k, v in options.items()}


def _observation_space(info: dict[str, Any]) -> Box:
    width = info["obs_width"]
    if info["obs_kind"] == "dense":
        low = np.array(info["obs_low_per_dim"] or [info["obs_low"]] * width, dtype=np.float64)
        high = np.array(info["obs_high_per_dim"] or [info["obs_high"]] * width, dtype=np.float64)
        # C++ marks "no bound" with the extreme doubles; gymnasium spells it +-inf.
        low[low == np.finfo(np.float64).min] = -np.inf
        high[high == np.finfo(np.float64).max] = np.inf
        return Box(low, high, dtype=np.float64)
    if info["obs_mode"] == "dense":
        return Box(0, 1, shape=(width,), dtype=np.uint8)
    # sparse: sorted indices of the ones, then -1 padding
    return Box(-1, info["obs_dim"] - 1, shape=(width,), dtype=np.int32)


class Env(_msp.EnvCore):
    """One msp environment with gymnasium 1.0's ``Env`` interface.

    ``reset(*, seed=None, options=None) -> (obs, info)``;
    ``step(action) -> (obs, reward, terminated, truncated, info)``, where
    ``terminated`` is the environment's own end (goal, fall) and
    ``truncated`` its step cap; ``observation_space``, ``action_space``,
    ``close()``, ``render()`` (text), ``np_random``, ``spec``, ``unwrapped``.

    Resets draw from msp's own generator (CPython's Mersenne Twister, as
    Python MazeBase and ``msp env play --seed`` do), so ``reset(seed=n)``
    reproduces msp's episodes, not gymnasium's numpy draws.
    """

    metadata: dict[str, Any] = {"render_modes": ["ansi"], "render_fps": None}

    def __init__(self, name: str, options: dict[str, str], obs_mode: str, spec: EnvSpec,
                 render_mode: str | None = None):
        super().__init__(name, options, obs_mode)
        if render_mode not in (None, "ansi"):
            raise _msp.InvalidOption(f"render_mode must be None or 'ansi', got {render_mode!r}")
        self.render_mode = render_mode
        self._facts = self._info()
        cap = self._facts["max_steps"]
        self.spec = dataclasses.replace(spec, max_episode_steps=cap if cap > 0 else None)
        self.observation_space = _observation_space(self._facts)
        self.action_space = Discrete(self._facts["num_actions"])
        self._np_random: np.random.Generator | None = None
        self._np_random_seed: int | None = None

    @property
    def action_names(self) -> list[str]:
        """The name of each action index."""
        return list(self._facts["action_names"])

    @property
    def unwrapped(self) -> Env:
        """The environment itself (msp's environments are not wrapped)."""
        return self

    @property
    def np_random(self) -> np.random.Generator:
        """A numpy Generator for the caller's own draws, seeded by ``reset(seed=)``.

        msp's resets do not draw from it (they use msp's generator).
        """
        if self._np_random is None:
            self._np_random, self._np_random_seed = np_random()
        return self._np_random

    @property
    def np_random_seed(self) -> int | None:
        """The seed ``np_random`` was made from (-1 if never seeded, as gymnasium)."""
        if self._np_random_seed is None:
            return -1
        return self._np_random_seed

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        """Starts an episode: ``(observation, info)``.

        ``seed`` (a non-negative int) reseeds msp's generator, and with it
        ``np_random``, ``action_space`` and ``observation_space``; None
        continues the stream (seeded from entropy the first time).
        ``options`` must be None or empty: msp's resets take none.
        """
        if options:
            raise _msp.InvalidOption(f"{self.spec.id}: reset() takes no options, got {sorted(options)}")
        if seed is not None:
            seed = operator.index(seed)
            if seed < 0:
                raise ValueError(f"seed must be a non-negative integer, got {seed}")
        obs = self._reset(seed)
        if seed is not None:
            self._np_random, self._np_random_seed = np_random(seed)
            self.action_space.seed(seed)
            self.observation_space.seed(seed)
        return obs, {}

    def observe(self) -> Any:
        """The current observation, as ``reset`` and ``step`` return it (a fresh array)."""
        return self._observe()

    def render(self) -> str | None:
        """The text drawing of the state when ``render_mode="ansi"``, else None (gymnasium's convention)."""
        if self.render_mode is None:
            return None
        return self._render()

    def close(self) -> None:
        """Frees the environment; a second close does nothing. Later calls raise ClosedEnvError."""
        self._close()

    def __enter__(self) -> Env:
        return self

    def __exit__(self, *exc: Any) -> bool:
        self.close()
        return False

    def __repr__(self) -> str:
        return f"<msp.Env {self.spec.id}{' (closed)' if self.closed else ''}>"


class ClassicControlEnv(Env):
    """Acrobot, CartPole or MountainCar: gym 0.10.5's ``env.state`` as well."""

    @property
    def state(self) -> np.ndarray:
        """The physical state as gym 0.10.5 names it, a read-only float64 copy.

        Acrobot (theta1, theta2, dtheta1, dtheta2), CartPole (x, x_dot,
        theta, theta_dot), MountainCar (position, velocity). Assigning a
        sequence of that length starts a fresh episode from it (step count
        and flags cleared): the way the golden traces set their start.
        """
        s = self._get_state()
        s.flags.writeable = False
        return s

    @state.setter
    def state(self, value: Any) -> None:
        self._set_state(value)


class MazeBaseEnv(Env):
    """MazeBase Light Key, with explicit maps and the game's own fields.

    Observations: ``obs_mode="dense"`` (default) the W*H*78 uint8 0/1 feature
    grid, flat index ``(x*H + y)*78 + c``; ``obs_mode="sparse"`` the sorted
    int32 indices of its ones, padded with -1 to ``max_obs_nnz`` (the form
    msp's agents use).
    """

    vocabulary: list[str] = list(_msp.mazebase_vocabulary())
    """The 78 feature words, in channel order."""

    def load_items(self, items: list[dict[str, Any]], last_reward: float = 0.0) -> tuple[Any, dict]:
        """Places an explicit map (the golden traces' item list) and returns ``(obs, info)``.

        ``last_reward`` is what MazeBase's ``reward()`` reports before the
        first act. Raises msp.ParseError naming the item for a bad list.
        """
        self._load_items(json.dumps(items), float(last_reward))
        return self._observe(), {}

    def items(self) -> list[dict[str, Any]]:
        """The current item list in insertion order (the agent where it stands)."""
        return json.loads(self._items())

    def maze_state(self) -> dict[str, Any]:
        """The game's fields: agent, goal, switch and door positions, switch_state, door_open, is_over,
        reward (MazeBase's reward()), reward_so_far, steps, generation_attempts, wall, side."""
        return self._maze_state()

    def display(self) -> str:
        """MazeBase's ``display()`` output, byte for byte (ANSI colours included)."""
        return self._display()



def make(name: str, *, render_mode: str | None = None, **options: Any) -> Env:
    """Builds an environment by gym id or msp name, with its options as keywords.

    ``msp.make("CartPole-v1")``, ``msp.make("acrobot", max_steps=1000)``,
    ``msp.make("mazebase-lightkey", width=8, height=8, obs_mode="sparse")``.
    Every option of ``msp env list`` is a keyword (bools, ints, floats or
    strings); ``max_episode_steps`` is gymnasium's name for ``max_steps``.
    An unknown name or option, or a value out of range, raises
    msp.InvalidOption (a ValueError) with msp's message.
    """
    msp_name, opts, obs_mode = _resolve(name, options)
    if msp_name not in _msp.env_names():
        raise _msp.InvalidOption(f"unknown environment {name!r}; known: {', '.join(env_ids())}")
    cls = _CLASSES.get(msp_name, Env)
    return cls(msp_name, _option_strings(opts), obs_mode, EnvSpec(name, msp_name, dict(opts), None),
               render_mode=render_mode)


_CLASSES: dict[str, type[Env]] = {"acrobot": ClassicControlEnv, "cartpole": ClassicControlEnv,
                                  "mountaincar": ClassicControlEnv, "mazebase-lightkey": MazeBaseEnv}

"""msp from Python: msp's exact, fast environments with gymnasium 1.0's interface.

    import msp
    env = msp.make("Acrobot-v1")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    envs = msp.vector.make("Acrobot-v1", num_envs=256, seed=0, num_threads=2)

See docs/python.md. The C++ extension is msp._msp, defined topic by topic
(python/src/); each topic's Python side is a submodule here.
"""

from msp._msp import (ClosedEnvError, ConcurrentUseError, EnvError, InvalidAction, InvalidOption, ParseError,
                      ResetNeeded)
from msp._version import __version__
from msp import spaces
from msp.envs import ClassicControlEnv, Env, EnvSpec, MazeBaseEnv, describe, env_ids, make
from msp import vector

__all__ = [
    "__version__", "make", "env_ids", "describe", "Env", "ClassicControlEnv", "MazeBaseEnv", "EnvSpec", "spaces",
    "vector", "EnvError", "ClosedEnvError", "ResetNeeded", "ConcurrentUseError", "InvalidAction", "InvalidOption",
    "ParseError",
]

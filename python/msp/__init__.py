"""msp from Python: msp's exact, fast environments with gymnasium 1.0's interface.

    import msp
    env = msp.make("Acrobot-v1")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    envs = msp.vector.make("Acrobot-v1", num_envs=256, seed=0, num_threads=2)

    msp.train({"env": "acrobot", "target_episodes": 2000}, out="runs/a")
    rewards = msp.read_log("runs/a")        # a pandas DataFrame of the target episodes

See docs/python.md. The C++ extension is msp._msp, defined topic by topic
(python/src/); each topic's Python side is a submodule here.
"""

import os as _os

# Note [tuned at start] (autograd/allocator.cpp): the C++ libraries tune glibc's malloc when they are
# loaded, unless MSP_MALLOC=default; importing msp must not change the interpreter's malloc, so the
# extension loads with MSP_MALLOC=default (msp.train tunes it, as `msp train` does).
_malloc_before = _os.environ.get("MSP_MALLOC")
_os.environ["MSP_MALLOC"] = "default"
try:
    from msp import _msp
finally:
    if _malloc_before is None:
        del _os.environ["MSP_MALLOC"]
    else:
        _os.environ["MSP_MALLOC"] = _malloc_before
from msp._msp import (ClosedEnvError, ConcurrentUseError, EnvError, InvalidAction, InvalidOption, ParseError,
                      ResetNeeded)
from msp._version import __version__
from msp import spaces
from msp.envs import ClassicControlEnv, Env, EnvSpec, MazeBaseEnv, describe, env_ids, make
from msp import vector
from msp import experiments
from msp.experiments import (Experiment, read_config, read_experiment, read_exploration, read_log, read_summary,
                             resolved_config, resume, train, write_report)

_EXPERIMENT_ERRORS = ["ExperimentError", "InputError", "ConfigError", "RunFolderError", "DamagedRunError", "LogError",
                      "ReportError", "OutputError", "NonFiniteError", "Interrupted", "TrainingError"]
if _msp.has_experiments:  # Note [python experiments] (python/CMakeLists.txt)
    from msp._msp import (ConfigError, DamagedRunError, ExperimentError, InputError, Interrupted, LogError,
                          NonFiniteError, OutputError, ReportError, RunFolderError, TrainingError)

__all__ = [
    "__version__", "make", "env_ids", "describe", "Env", "ClassicControlEnv", "MazeBaseEnv", "EnvSpec", "spaces",
    "vector", "EnvError", "ClosedEnvError", "ResetNeeded", "ConcurrentUseError", "InvalidAction", "InvalidOption",
    "ParseError", "experiments", "train", "resume", "resolved_config", "read_log", "read_summary",
    "read_exploration", "read_config", "read_experiment", "write_report", "Experiment",
] + (_EXPERIMENT_ERRORS if _msp.has_experiments else [])

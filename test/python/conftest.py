"""Shared fixtures of the pytest suites of the msp Python module (docs/python.md).

CTest runs each file with PYTHONPATH set to the build's python/ folder
(test/python/CMakeLists.txt); scripts/check-install.sh runs
test_install.py against the installed package.
"""

import pathlib

import pytest

REFERENCE = pathlib.Path(__file__).resolve().parents[1] / "data" / "reference"

# Every environment make() accepts, and the extra observation form of MazeBase.
CASES = [
    ("Acrobot-v1", {}),
    ("CartPole-v0", {}),
    ("CartPole-v1", {}),
    ("MountainCar-v0", {}),
    ("acrobot", {}),
    ("cartpole", {}),
    ("mountaincar", {}),
    ("mountaincar", {"reward": "sparse"}),
    ("mazebase-lightkey", {}),
    ("mazebase-lightkey", {"obs_mode": "sparse"}),
    ("mazebase-lightkey", {"width": 5, "height": 4, "max_steps": 20, "goal_side": "far"}),
]


def case_id(case):
    name, opts = case
    return name + "".join(f"-{k}={v}" for k, v in sorted(opts.items()))


@pytest.fixture(params=CASES, ids=[case_id(c) for c in CASES])
def case(request):
    return request.param

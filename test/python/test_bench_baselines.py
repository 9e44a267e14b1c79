"""The numpy baselines of bench/python/bench_envs.py do msp's Acrobot step (docs/performance.md, "Python").

A ratio against a baseline means something only if the baseline does the same work; these tests run
the checks the benchmark runs before it times anything, and check that they can fail.
"""

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bench" / "python"))
import bench_envs  # noqa: E402

import msp  # noqa: E402


def test_every_baseline_follows_msp_trajectory():
    assert bench_envs.check_numpy_matches_msp() < 1e-12


@pytest.mark.parametrize("env_class", [bench_envs.NumpyAcrobot, bench_envs.Gym0105Acrobot])
def test_one_env_baselines_agree_on_flags_and_rewards(env_class):
    env = msp.make("acrobot", max_steps=bench_envs.CAP)
    ref = env_class(0)
    start = [0.1, 0.0, 0.0, 0.0]
    env.state = start
    ref.state = np.array(start)
    # Acrobot is chaotic: numpy's last-bit differences from glibc grow along a trajectory, so the
    # observations are compared over the first 200 steps, as the benchmark's own check does.
    actions = [2 if (k // 9) % 2 == 0 else 0 for k in range(200)]
    for a in actions:
        o1, r1, t1, u1, _ = env.step(a)
        o2, r2, t2, u2, _ = ref.step(a)
        assert (r1, t1, u1) == (r2, t2, u2)
        np.testing.assert_allclose(o1, o2, rtol=0, atol=1e-6)
        if t1 or u1:
            break


def test_gym_port_truncates_at_the_cap():
    env = bench_envs.Gym0105Acrobot(3)
    flags = []
    for _ in range(bench_envs.CAP):
        _, _, terminated, truncated, _ = env.step(1)
        flags.append(truncated)
        if terminated:
            pytest.skip("a zero-torque episode reached the goal")
    assert flags[-1] and not any(flags[:-1])


def test_check_fails_on_a_wrong_step(monkeypatch):
    monkeypatch.setattr(bench_envs, "DT", 0.21)
    with pytest.raises(SystemExit, match="departs"):
        bench_envs.check_numpy_matches_msp()

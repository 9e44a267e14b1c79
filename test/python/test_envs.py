"""msp.make's environments against gymnasium 1.0's Env contract, in the manner of
gymnasium.utils.env_checker.check_env, over every environment (conftest.CASES)."""

import math

import numpy as np
import pytest

import msp
from conftest import CASES

import msp.spaces as spaces


def test_every_registered_environment_is_covered():
    names = {name for name, _ in CASES}
    assert set(msp.env_ids()) <= names
    assert set(msp.env_ids()) == {"Acrobot-v1", "CartPole-v0", "CartPole-v1", "MountainCar-v0"} | set(
        msp._msp.env_names())


def check_obs(space, obs):
    assert isinstance(obs, np.ndarray)
    assert obs.dtype == space.dtype
    assert obs.shape == space.shape
    assert space.contains(obs), obs


def test_check_env(case):
    name, opts = case
    env = msp.make(name, **opts)
    assert isinstance(env, msp.Env)
    assert isinstance(env.observation_space, spaces.Box)
    assert isinstance(env.action_space, spaces.Discrete)
    assert env.action_space.n == len(env.action_names)
    assert env.unwrapped is env
    assert env.spec.id == name

    # reset: (obs, info), obs in the space; same seed, same observation; no seed continues the stream.
    obs, info = env.reset(seed=123)
    assert info == {}
    check_obs(env.observation_space, obs)
    obs2, _ = env.reset(seed=123)
    np.testing.assert_array_equal(obs, obs2)
    assert env.np_random_seed == 123
    later = [env.reset()[0] for _ in range(5)]
    assert any(not np.array_equal(o, obs) for o in later), "reset() without a seed repeats the seeded start"
    other = msp.make(name, **opts)
    other.reset(seed=123)
    np.testing.assert_array_equal(later[0], other.reset()[0])

    # step: the types of gymnasium's 5-tuple, obs in the space.
    env.reset(seed=7)
    prev_obs = env.observe()
    kept = prev_obs.copy()
    for _ in range(50):
        action = env.action_space.sample()
        assert env.action_space.contains(action)
        obs, reward, terminated, truncated, info = env.step(action)
        check_obs(env.observation_space, obs)
        assert type(reward) is float
        assert type(terminated) is bool and type(truncated) is bool
        assert info == {}
        if terminated or truncated:
            env.reset()
    # The data-reuse check: a later step must not write into an observation already returned.
    np.testing.assert_array_equal(prev_obs, kept)

    # Determinism: two environments, one seed, one action sequence.
    a, b = msp.make(name, **opts), msp.make(name, **opts)
    oa, _ = a.reset(seed=99)
    ob, _ = b.reset(seed=99)
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(5)
    for _ in range(100):
        act = int(rng.integers(a.action_space.n))
        ra, rb = a.step(act), b.step(act)
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[1:4] == rb[1:4]
        if ra[2] or ra[3]:
            np.testing.assert_array_equal(a.reset()[0], b.reset()[0])

    # render: text in "ansi" mode, None without a mode.
    assert env.render() is None
    text = msp.make(name, render_mode="ansi", **opts)
    text.reset(seed=1)
    assert isinstance(text.render(), str) and text.render()

    # close: twice is fine, and later calls say the environment is closed.
    env.close()
    env.close()
    assert env.closed
    with pytest.raises(msp.ClosedEnvError):
        env.step(0)
    with pytest.raises(msp.ClosedEnvError):
        env.reset()


def test_spaces_are_seeded_by_reset(case):
    name, opts = case
    env = msp.make(name, **opts)
    env.reset(seed=5)
    first = [env.action_space.sample() for _ in range(10)], env.observation_space.sample(), env.np_random.random()
    env.reset(seed=5)
    again = [env.action_space.sample() for _ in range(10)], env.observation_space.sample(), env.np_random.random()
    assert first[0] == again[0]
    np.testing.assert_array_equal(first[1], again[1])
    assert first[2] == again[2]
    env.action_space.seed(11)
    mine = [env.action_space.sample() for _ in range(10)]
    env.action_space.seed(11)
    assert mine == [env.action_space.sample() for _ in range(10)]


def test_observation_dtypes_and_bounds():
    acro = msp.make("Acrobot-v1")
    assert acro.observation_space.dtype == np.float64
    high = np.array([1, 1, 1, 1, 4 * np.pi, 9 * np.pi])
    np.testing.assert_array_equal(acro.observation_space.high, high)
    np.testing.assert_array_equal(acro.observation_space.low, -high)
    cart = msp.make("CartPole-v1")
    assert np.all(np.isinf(cart.observation_space.high)) and not cart.observation_space.is_bounded()
    car = msp.make("MountainCar-v0")
    np.testing.assert_array_equal(car.observation_space.low, [-1.2, -0.07])
    np.testing.assert_array_equal(car.observation_space.high, [0.6, 0.07])
    dense = msp.make("mazebase-lightkey")
    assert dense.observation_space.dtype == np.uint8 and dense.observation_space.shape == (10 * 10 * 78,)
    sparse = msp.make("mazebase-lightkey", obs_mode="sparse")
    assert sparse.observation_space.dtype == np.int32
    assert sparse.observation_space.low[0] == -1 and sparse.observation_space.high[0] == 7799


def test_gym_ids_set_the_gym_step_caps():
    for name, cap in [("Acrobot-v1", 500), ("CartPole-v0", 200), ("CartPole-v1", 500), ("MountainCar-v0", 200)]:
        assert msp.make(name).spec.max_episode_steps == cap
    assert msp.make("CartPole-v1", max_episode_steps=30).spec.max_episode_steps == 30
    assert msp.make("acrobot", max_steps=0).spec.max_episode_steps is None


def test_truncated_is_the_cap_and_terminated_the_goal():
    env = msp.make("acrobot", max_steps=5)
    env.reset(seed=0)
    flags = [env.step(1)[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]

    car = msp.make("MountainCar-v0")
    car.reset(seed=0)
    car.unwrapped.state = [0.49, 0.05]  # one push right from the flag
    obs, reward, terminated, truncated, _ = car.step(2)
    assert terminated and not truncated and reward == -1.0 and obs[0] >= 0.5

    sparse = msp.make("mountaincar", reward="sparse")
    sparse.reset(seed=0)
    sparse.state = [0.49, 0.05]
    assert sparse.step(2)[1:3] == (1.0, True)

    pole = msp.make("CartPole-v1")
    pole.reset(seed=0)
    pole.state = [0.0, 0.0, 0.2, 2.0]
    steps = 0
    while True:
        _, reward, terminated, truncated, _ = pole.step(1)
        steps += 1
        if terminated:
            break
    assert reward == 1.0 and not truncated and steps < 10


def test_classic_state_reads_and_writes_float64():
    env = msp.make("acrobot")
    obs, _ = env.reset(seed=3)
    s = env.unwrapped.state
    assert s.dtype == np.float64 and s.shape == (4,) and not s.flags.writeable
    # math's cos/sin are glibc's, as the C++ step's (numpy's SIMD ones may differ in the last bit).
    np.testing.assert_array_equal(obs, [math.cos(s[0]), math.sin(s[0]), math.cos(s[1]), math.sin(s[1]), s[2], s[3]])
    env.state = np.array([0.1, -0.2, 0.3, -0.4])
    np.testing.assert_array_equal(env.state, [0.1, -0.2, 0.3, -0.4])
    with pytest.raises(ValueError):
        env.state = [0.0, 0.0, 0.0]
    with pytest.raises(ValueError):
        env.state = [0.0, np.nan, 0.0, 0.0]
    with pytest.raises(ValueError):
        env.state[0] = 1.0  # a read-only copy: assign the whole state
    # Setting a state makes the environment steppable without a reset (trace replay).
    fresh = msp.make("cartpole")
    fresh.state = [0.0, 0.0, 0.0, 0.0]
    assert fresh.step(1)[0][1] > 0


def test_resets_follow_msps_generator():
    # Acrobot draws (th1, th2, dth1, dth2) from U(-0.1, 0.1) in that order with CPython's
    # generator (envs/acrobot.h): Python's own random module reproduces the start.
    import random

    rng = random.Random(42)
    expected = [rng.uniform(-0.1, 0.1) for _ in range(4)]
    env = msp.make("acrobot")
    env.reset(seed=42)
    np.testing.assert_array_equal(env.state, expected)


def test_mazebase_dense_and_sparse_observations_agree():
    dense = msp.make("mazebase-lightkey")
    sparse = msp.make("mazebase-lightkey", obs_mode="sparse")
    od, _ = dense.reset(seed=17)
    os_, _ = sparse.reset(seed=17)
    rng = np.random.default_rng(0)
    for _ in range(60):
        assert set(np.flatnonzero(od)) == set(os_[os_ >= 0])
        idx = os_[os_ >= 0]
        assert np.all(np.diff(idx) > 0) and np.all(os_[len(idx):] == -1)
        a = int(rng.integers(11))
        od, rd, td, trd, _ = dense.step(a)
        os_, rs, ts, trs, _ = sparse.step(a)
        assert (rd, td, trd) == (rs, ts, trs)
        if td or trd:
            od, _ = dense.reset()
            os_, _ = sparse.reset()
    assert dense.maze_state() == sparse.maze_state()
    assert len(msp.MazeBaseEnv.vocabulary) == 78


def test_describe_matches_msp_env_list():
    d = msp.describe("CartPole-v0")
    assert d["name"] == "cartpole" and "max_steps" in d["options"]
    assert "goal_side" in msp.describe("mazebase-lightkey")["options"]

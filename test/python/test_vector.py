"""msp.vector against gymnasium 1.0's vector conventions, and vector = scalar.

The reference for each autoreset mode is written here from scalar msp.make
environments exactly as gymnasium's SyncVectorEnv loops over its
sub-environments (gymnasium 1.0 for next-step, 1.1's AutoresetMode.SAME_STEP
for same-step): environment i reset with seed + i, then stepped; an ended
episode reset by the next step (next-step) or within the same step
(same-step). The vector environment must equal it bit for bit.
"""

import numpy as np
import pytest

import msp
import msp.spaces as spaces

# Short caps so that a few hundred steps see many episode ends, both truncations and terminations.
VECTOR_CASES = [
    ("acrobot", {"max_steps": 7}),
    ("CartPole-v1", {}),
    ("mountaincar", {"max_steps": 9}),
    ("mazebase-lightkey", {"width": 4, "height": 3, "max_steps": 12}),
    ("mazebase-lightkey", {"width": 4, "height": 3, "max_steps": 12, "obs_mode": "sparse"}),
]
IDS = ["acrobot", "cartpole", "mountaincar", "mazebase-dense", "mazebase-sparse"]


class SyncReference:
    """gymnasium's SyncVectorEnv step loop over scalar msp environments."""

    def __init__(self, name, opts, n, seed, mode):
        self.envs = [msp.make(name, **opts) for _ in range(n)]
        self.mode = mode
        self.autoreset = np.zeros(n, dtype=bool)
        self.obs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(self.envs)])

    def step(self, actions):
        n = len(self.envs)
        obs, rew = [], np.zeros(n)
        term, trunc = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        infos = {}
        for i, (env, a) in enumerate(zip(self.envs, actions)):
            if self.mode == "next_step" and self.autoreset[i]:
                o, _ = env.reset()
            else:
                o, rew[i], term[i], trunc[i], _ = env.step(a)
                if self.mode == "same_step" and (term[i] or trunc[i]):
                    infos.setdefault("final_obs", np.full(n, None, dtype=object))[i] = o
                    infos.setdefault("_final_obs", np.zeros(n, dtype=bool))[i] = True
                    infos.setdefault("final_info", {})
                    infos.setdefault("_final_info", np.zeros(n, dtype=bool))[i] = True
                    o, _ = env.reset()
            obs.append(o)
        self.autoreset = term | trunc
        return np.stack(obs), rew, term, trunc, infos


def assert_infos_equal(got, want):
    assert list(got) == list(want)
    for key, value in want.items():
        if key == "final_obs":
            assert got[key].dtype == object
            for g, w in zip(got[key], value):
                assert (g is None) == (w is None)
                if w is not None:
                    np.testing.assert_array_equal(g, w)
        elif isinstance(value, dict):
            assert_infos_equal(got[key], value)
        else:
            assert got[key].dtype == value.dtype
            np.testing.assert_array_equal(got[key], value)


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("case", VECTOR_CASES, ids=IDS)
def test_vector_equals_scalar_runs(case, threads, mode):
    name, opts = case
    n, seed = 5, 40
    vec = msp.vector.make(name, n, seed=seed, num_threads=threads, autoreset_mode=mode, **opts)
    ref = SyncReference(name, opts, n, seed, mode)
    obs, infos = vec.reset()
    assert infos == {}
    np.testing.assert_array_equal(obs, ref.obs)
    rng = np.random.default_rng(3)
    terms = truncs = 0
    for t in range(300):
        actions = rng.integers(vec.single_action_space.n, size=n)
        got = vec.step(actions)
        want = ref.step(actions)
        for g, w, what in zip(got[:4], want[:4], ("obs", "rewards", "terminated", "truncated")):
            assert g.dtype == w.dtype, what
            np.testing.assert_array_equal(g, w, err_msg=f"{what} at step {t}")
        assert_infos_equal(got[4], want[4])
        terms += int(np.sum(got[2]))
        truncs += int(np.sum(got[3]))
        assert vec.observation_space.contains(got[0])
    # Both kinds of episode end were exercised (random MountainCar and Acrobot never reach their goals).
    assert truncs > 10 or name == "CartPole-v1"
    assert terms > 10 or name in ("acrobot", "mountaincar")


def test_next_step_autoreset_semantics():
    # gymnasium 1.0: the step after an end returns the reset observation, reward 0 and False flags,
    # ignoring its action.
    vec = msp.vector.make("acrobot", 2, seed=0, max_steps=3)
    first, _ = vec.reset()
    for _ in range(3):
        obs, rew, term, trunc, infos = vec.step([1, 1])
    assert np.all(trunc) and not np.any(term) and infos == {}
    obs, rew, term, trunc, infos = vec.step([0, 2])  # actions ignored: these steps reset
    np.testing.assert_array_equal(rew, [0.0, 0.0])
    assert not np.any(term | trunc)
    scalar = msp.make("acrobot", max_steps=3)
    scalar.reset(seed=0)
    for _ in range(3):
        scalar.step(1)
    np.testing.assert_array_equal(obs[0], scalar.reset()[0])


def test_same_step_autoreset_semantics():
    vec = msp.vector.make("acrobot", 3, seed=0, max_steps=2, autoreset_mode="same_step")
    vec.reset()
    obs, rew, term, trunc, infos = vec.step([1, 1, 1])
    assert infos == {}
    obs, rew, term, trunc, infos = vec.step([1, 1, 1])
    assert np.all(trunc) and np.all(rew == -1.0)
    assert list(infos) == ["final_obs", "_final_obs", "final_info", "_final_info"]
    assert infos["final_obs"].dtype == object and infos["final_info"] == {}
    np.testing.assert_array_equal(infos["_final_obs"], [True, True, True])
    scalar = msp.make("acrobot", max_steps=2)
    scalar.reset(seed=1)
    scalar.step(1)
    final = scalar.step(1)[0]
    np.testing.assert_array_equal(infos["final_obs"][1], final)
    np.testing.assert_array_equal(obs[1], scalar.reset()[0])  # the reset happened in the same step
    obs, rew, term, trunc, infos = vec.step([1, 1, 1])
    assert infos == {} and not np.any(trunc)
    assert vec.metadata["autoreset_mode"] == "same_step"


def test_vector_spaces_follow_gymnasium():
    vec = msp.vector.make("CartPole-v1", 8, seed=0)
    assert vec.num_envs == 8
    assert isinstance(vec.single_observation_space, spaces.Box) and vec.single_observation_space.shape == (4,)
    assert isinstance(vec.observation_space, spaces.Box) and vec.observation_space.shape == (8, 4)
    assert vec.observation_space.dtype == np.float64
    assert isinstance(vec.action_space, spaces.MultiDiscrete)
    np.testing.assert_array_equal(vec.action_space.nvec, [2] * 8)
    assert vec.single_action_space == spaces.Discrete(2)
    obs, _ = vec.reset()
    assert vec.observation_space.contains(obs)
    a = vec.action_space.sample()
    assert vec.action_space.contains(a) and a.dtype == np.int64
    vec.step(a)
    # reset(seed=) seeds the spaces too.
    vec.reset(seed=9)
    s1 = vec.action_space.sample()
    vec.reset(seed=9)
    np.testing.assert_array_equal(s1, vec.action_space.sample())


def test_reset_seeds():
    vec = msp.vector.make("acrobot", 3)
    obs, _ = vec.reset(seed=10)
    for i in range(3):
        np.testing.assert_array_equal(obs[i], msp.make("acrobot").reset(seed=10 + i)[0])
    obs, _ = vec.reset(seed=[5, None, 7])
    np.testing.assert_array_equal(obs[0], msp.make("acrobot").reset(seed=5)[0])
    np.testing.assert_array_equal(obs[2], msp.make("acrobot").reset(seed=7)[0])
    second = msp.make("acrobot")
    second.reset(seed=11)
    np.testing.assert_array_equal(obs[1], second.reset()[0])  # None: env 1's stream continues
    with pytest.raises(ValueError):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError):
        vec.reset(seed=-1)
    with pytest.raises(msp.InvalidOption):
        vec.reset(options={"x": 1})


def test_copy_semantics():
    vec = msp.vector.make("acrobot", 4, seed=0)
    obs0, _ = vec.reset()
    obs1 = vec.step(np.ones(4, dtype=np.int64))[0]
    kept = obs1.copy()
    vec.step(np.ones(4, dtype=np.int64))
    np.testing.assert_array_equal(obs1, kept)  # copy=True: fresh arrays
    assert not np.array_equal(obs0, obs1)

    shared = msp.vector.make("acrobot", 4, seed=0, copy=False)
    a, _ = shared.reset()
    b = shared.step(np.ones(4, dtype=np.int64))
    c = shared.step(np.ones(4, dtype=np.int64))
    assert b[0] is c[0] and b[1] is c[1]  # copy=False: the environment's own buffers
    assert a is b[0]


def test_mazebase_vector_dense_and_sparse_agree():
    dense = msp.vector.make("mazebase-lightkey", 6, seed=2, max_steps=15)
    sparse = msp.vector.make("mazebase-lightkey", 6, seed=2, max_steps=15, obs_mode="sparse")
    od, _ = dense.reset()
    os_, _ = sparse.reset()
    assert od.dtype == np.uint8 and od.shape == (6, 7800)
    assert os_.dtype == np.int32 and os_.shape == (6, 310)
    rng = np.random.default_rng(1)
    for _ in range(100):
        for i in range(6):
            assert np.flatnonzero(od[i]).tolist() == os_[i][os_[i] >= 0].tolist()
        a = rng.integers(11, size=6)
        od, rd, td, trd, _ = dense.step(a)
        os_, rs, ts, trs, _ = sparse.step(a)
        np.testing.assert_array_equal(rd, rs)
        np.testing.assert_array_equal(td | trd, ts | trs)


def test_many_threads_and_envs_equal_one_thread():
    # Short episodes, so that most steps end or reset some environment: the
    # threads then write neighbouring environments' autoreset flags at once
    # (a packed flag array lost bits here; vector.cpp, Note [one byte per
    # environment]). 37 environments: no thread count divides them evenly.
    for mode, max_steps in (("sparse", 20), ("sparse", 3), ("dense", 2)):
        runs = []
        for threads in (1, 2, 3, 5):
            vec = msp.vector.make("mazebase-lightkey", 37, seed=100, num_threads=threads, max_steps=max_steps,
                                  obs_mode=mode)
            obs, _ = vec.reset()
            rng = np.random.default_rng(8)
            out = [obs]
            for _ in range(120):
                out.append(vec.step(rng.integers(11, size=37))[0])
            runs.append(np.stack(out))
            assert vec.num_threads == threads
        for other in runs[1:]:
            np.testing.assert_array_equal(runs[0], other)


def test_close_and_context_manager():
    with msp.vector.make("cartpole", 2, num_threads=2) as vec:
        vec.reset(seed=0)
    assert vec.closed
    vec.close()
    with pytest.raises(msp.ClosedEnvError):
        vec.step([0, 0])
    with pytest.raises(msp.ClosedEnvError):
        vec.reset()


def test_gymnasium_autoreset_enum_values_are_accepted():
    class Mode:  # stands in for gymnasium.vector.AutoresetMode.SAME_STEP
        value = "SameStep"

    assert msp.vector.make("cartpole", 1, autoreset_mode=Mode()).autoreset_mode == "same_step"
    with pytest.raises(ValueError):
        msp.vector.make("cartpole", 1, autoreset_mode="disabled")

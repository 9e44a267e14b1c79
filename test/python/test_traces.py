"""The golden traces of test/data/reference/ replayed through the Python step, bit for bit.

The classic-control traces are gym 0.10.5's own output; the MazeBase ones
Python MazeBase's (test/data/reference/README.md). Every float is Python's
repr of the original double, so ``json`` recovers it exactly and the checks
are ``==``: no tolerance. The C++ replay (envs/traces.cpp,
envs/mazebase_traces.cpp) is the model.
"""

import json

import numpy as np
import pytest

import msp
from conftest import REFERENCE

CLASSIC = json.loads((REFERENCE / "classic_control_traces.json").read_text())
MAZEBASE = json.loads((REFERENCE / "mazebase_lightkey_traces.json").read_text())


def exact(got, want, what):
    got = np.asarray(got, dtype=np.float64)
    want = np.asarray(want, dtype=np.float64)
    assert got.shape == want.shape, what
    bad = np.flatnonzero(got != want)
    assert bad.size == 0, f"{what}[{bad[0]}] = {got.flat[bad[0]]!r}, trace {want.flat[bad[0]]!r}"


@pytest.mark.parametrize("env_name", ["acrobot", "cartpole", "mountaincar"])
def test_classic_control_rollouts_are_bit_identical(env_name):
    episodes = CLASSIC[env_name]["episodes"]
    assert episodes
    steps = 0
    for ep in episodes:
        env = msp.make(env_name, max_steps=0)  # the traces ran the bare environments
        env.unwrapped.state = ep["initial_state"]
        exact(env.observe(), ep["initial_obs"], f"episode {ep['id']} initial_obs")
        for t, action in enumerate(ep["actions"]):
            obs, reward, terminated, truncated, _ = env.step(action)
            where = f"episode {ep['id']} step {t}"
            exact(env.state, ep["states"][t], where + " state")
            exact(obs, ep["obs"][t], where + " obs")
            assert reward == ep["rewards"][t], where
            assert terminated == ep["terminals"][t], where
            assert not truncated
        steps += len(ep["actions"])
    assert steps == {"acrobot": 8526, "cartpole": 1123, "mountaincar": 3765}[env_name]


@pytest.mark.parametrize("env_name", ["acrobot", "cartpole", "mountaincar"])
def test_classic_control_one_step_from_every_recorded_state(env_name):
    env = msp.make(env_name, max_steps=0)
    for ep in CLASSIC[env_name]["episodes"]:
        prev = ep["initial_state"]
        for t, action in enumerate(ep["actions"]):
            env.state = prev
            obs, reward, terminated, _, _ = env.step(action)
            exact(env.state, ep["states"][t], f"episode {ep['id']} step {t} state")
            exact(obs, ep["obs"][t], f"episode {ep['id']} step {t} obs")
            assert (reward, terminated) == (ep["rewards"][t], ep["terminals"][t])
            prev = ep["states"][t]


def ones(obs):
    """The sorted indices of the ones of a MazeBase observation in either form."""
    if obs.dtype == np.int32:
        return obs[obs >= 0].tolist()
    return np.flatnonzero(obs).tolist()


def check_state(env, obs, rec, where, reward_key=None):
    s = env.maze_state()
    assert list(s["agent"]) == rec["agent"], where
    assert s["switch_state"] == rec["switch_state"], where
    assert s["door_open"] == rec["door_isopen"], where
    assert s["is_over"] == rec["is_over"], where
    if reward_key is not None:
        assert s["reward"] == rec[reward_key], where
    assert s["reward_so_far"] == rec["reward_so_far"], where
    assert ones(obs) == rec["obs_nonzero"], where


def same_item(got, want):
    keys = {"Switch": ("state", "nstates"), "Door": ("state", "isopen"), "Goal": ("goal_id",)}.get(want["type"], ())
    return all(got.get(k) == want.get(k) for k in ("type", "x", "y") + keys)


def test_mazebase_traces_replay_from_items_and_from_seeds():
    assert MAZEBASE["actions"] == msp.make("mazebase-lightkey").action_names
    assert MAZEBASE["vocabulary"] == msp.MazeBaseEnv.vocabulary
    steps = 0
    for e, ep in enumerate(MAZEBASE["episodes"]):
        size = {"width": ep["width"], "height": ep["height"]}
        label = f"episode {e} (seed {ep['seed']}, {ep['kind']})"
        init = ep["initial"]

        # (a) the explicit item list, in both observation forms
        loaded = msp.make("mazebase-lightkey", obs_mode="sparse", **size)
        obs_sparse, _ = loaded.load_items(ep["items"], init["reward_reported"])
        check_state(loaded, obs_sparse, init, label + " from items", "reward_reported")
        assert loaded.display() == ep["display_initial"], label
        dense = msp.make("mazebase-lightkey", **size)
        obs_dense, _ = dense.load_items(ep["items"], init["reward_reported"])
        assert ones(obs_dense) == init["obs_nonzero"]

        # (b) the map regenerated from the seed: msp's reset(seed=) is Python MazeBase's random.seed()
        seeded = msp.make("mazebase-lightkey", obs_mode="sparse", **size)
        obs_seeded, _ = seeded.reset(seed=ep["seed"])
        s = seeded.maze_state()
        assert s["generation_attempts"] == ep["generation_attempts"], label
        if "wall" in ep:
            assert [s["wall"][k] for k in ("dim", "line", "opening")] == [ep["wall"][k] for k in
                                                                          ("dim", "line", "opening")], label
            assert list(s["door"]) == ep["wall"]["door_xy"], label
        if "side" in ep:
            assert s["side"] == ep["side"], label
        got_items = seeded.items()
        assert len(got_items) == len(ep["items"]), label
        for i, (g, w) in enumerate(zip(got_items, ep["items"])):
            assert same_item(g, w), f"{label} item {i}: {g} != {w}"
        # The reported reward after reset is MazeBase's stale one unless the game is over at once.
        check_state(seeded, obs_seeded, init, label + " from seed", "reward_reported" if s["is_over"] else None)
        assert seeded.display() == ep["display_initial"], label

        for t, st in enumerate(ep["steps"]):
            action = MAZEBASE["actions"].index(st["action"])
            for env, kind in ((loaded, "items"), (seeded, "seed"), (dense, "items, dense")):
                where = f"{label} from {kind}, step {t + 1} ({st['action']})"
                assert env.maze_state()["is_over"] == st["ignored_because_over"], where
                obs, reward, terminated, truncated, _ = env.step(action)
                assert reward == st["reward"], where
                assert terminated == st["is_over"] and not truncated, where
                check_state(env, obs, st, where, "reward")
            steps += 1
    assert steps == 743

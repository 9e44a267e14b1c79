"""Bad inputs raise clear Python exceptions, never crash; concurrent use is refused; fork is safe.

The fuzz tests draw arguments from a fixed-seed generator written here (a
small stand-in for hypothesis, which Debian 12's python3 has, but this
project does not depend on): ints of every size, floats, NaN, strings,
None, containers, numpy scalars and arrays of every dtype and shape, and
objects whose conversion methods raise or misbehave. A crash would end the
pytest process and fail the test; a wrong acceptance fails the oracle.
"""

import os
import random
import select
import threading
import time

import numpy as np
import pytest

import msp

ALLOWED = (TypeError, ValueError, OverflowError, msp.EnvError)


class RaisingIndex:
    def __index__(self):
        raise RuntimeError("boom from __index__")


class WrongIndex:
    def __index__(self):
        return "not an int"


class ArrayLike:
    def __init__(self, value):
        self.value = value

    def __array__(self, dtype=None):
        return np.asarray(self.value, dtype=dtype)


def random_value(rng: random.Random, depth: int = 0):
    kind = rng.randrange(16)
    if kind == 0:
        return rng.randrange(-5, 15)
    if kind == 1:
        return rng.choice([2**31, -2**31 - 1, 2**63, -2**63 - 1, 2**64, 10**30, -(10**30)])
    if kind == 2:
        return rng.choice([0.0, 1.0, -1.5, float("nan"), float("inf"), 1e308])
    if kind == 3:
        return rng.choice(["", "1", "abc", "0x1", " 2", "\x00"])
    if kind == 4:
        return rng.choice([None, True, False, b"\x01", 1j, object()])
    if kind == 5 and depth < 2:
        return [random_value(rng, depth + 1) for _ in range(rng.randrange(4))]
    if kind == 6 and depth < 2:
        return tuple(random_value(rng, depth + 1) for _ in range(rng.randrange(4)))
    if kind == 7:
        return {"a": 1}
    if kind == 8:
        dtype = rng.choice([np.int8, np.uint8, np.int16, np.int32, np.int64, np.uint64, np.float16, np.float32,
                            np.float64, np.bool_, np.complex64])
        return dtype(rng.randrange(0, 4))
    if kind in (9, 10):
        dtype = rng.choice([np.int8, np.uint8, np.int32, np.int64, np.uint32, np.uint64, np.float32, np.float64,
                            np.bool_, object, "U2"])
        shape = rng.choice([(), (1,), (3,), (4,), (2, 2), (0,), (5,)])
        values = np.array([rng.randrange(-2, 5) for _ in range(int(np.prod(shape)))]).reshape(shape)
        return values.astype(dtype)
    if kind == 11:
        return np.arange(8, dtype=np.int64)[::2]  # non-contiguous
    if kind == 12:
        return RaisingIndex()
    if kind == 13:
        return WrongIndex()
    if kind == 14:
        return ArrayLike([rng.randrange(3) for _ in range(rng.choice([3, 4]))])
    return rng.randrange(0, 3)


def is_valid_action(space, x):
    try:
        return space.contains(x)
    except OverflowError:  # gymnasium's Discrete.contains overflows on ints beyond int64
        return False


def test_fuzz_scalar_step():
    rng = random.Random(1234)
    for name in ("acrobot", "cartpole", "mountaincar", "mazebase-lightkey"):
        env = msp.make(name)
        env.reset(seed=0)
        accepted = rejected = 0
        for _ in range(1500):
            x = random_value(rng)
            valid = is_valid_action(env.action_space, x)
            try:
                result = env.step(x)
            except RuntimeError as e:
                assert "boom from __index__" in str(e), repr(e)
                rejected += 1
                continue
            except ALLOWED as e:
                assert not valid, f"{name}: valid action {x!r} raised {e!r}"
                assert str(e)
                rejected += 1
                continue
            assert valid, f"{name}: invalid action {x!r} was accepted"
            accepted += 1
            if result[2] or result[3]:
                env.reset()
        assert accepted > 100 and rejected > 500


def test_fuzz_vector_step():
    rng = random.Random(99)
    for threads in (1, 2):
        vec = msp.vector.make("acrobot", 4, seed=0, num_threads=threads)
        vec.reset()
        accepted = 0
        for _ in range(1500):
            x = random_value(rng)
            try:
                arr = np.asarray(x.value if isinstance(x, ArrayLike) else x)
            except (TypeError, ValueError):  # ragged nested lists, objects numpy cannot take
                arr = None
            valid = (arr is not None and arr.dtype.kind in "iu" and arr.shape == (4,) and bool(np.all(arr >= 0))
                     and bool(np.all(arr < 3)))
            try:
                vec.step(x)
            except RuntimeError as e:
                assert "boom from __index__" in str(e), repr(e)
                continue
            except ALLOWED as e:
                assert not valid, f"valid actions {x!r} raised {e!r}"
                continue
            assert valid, f"invalid actions {x!r} were accepted"
            accepted += 1
        assert accepted > 20


def test_fuzz_make_options_and_seeds():
    rng = random.Random(7)
    keys = ["max_steps", "width", "height", "block_pct", "water_pct", "goal_side", "fix_door_features", "reward",
            "obs_mode", "max_episode_steps", "nosuch", ""]
    for _ in range(600):
        name = rng.choice(["acrobot", "CartPole-v1", "mountaincar", "mazebase-lightkey", "nosuch"])
        opts = {rng.choice(keys): random_value(rng) for _ in range(rng.randrange(3))}
        try:
            env = msp.make(name, **opts)
        except ALLOWED as e:
            assert str(e)
            continue
        seed = random_value(rng)
        try:
            env.reset(seed=seed)
        except RuntimeError as e:  # the seed's own __index__ raised: it reaches the caller as itself
            assert isinstance(e, msp.EnvError) or "boom from __index__" in str(e), repr(e)
        except ALLOWED:
            pass
        env.close()


def test_fuzz_state_assignment():
    rng = random.Random(3)
    env = msp.make("acrobot")
    for _ in range(800):
        x = random_value(rng)
        try:
            env.state = x
        except ALLOWED:
            continue
        s = np.asarray(x, dtype=np.float64)
        assert s.shape == (4,) and np.all(np.isfinite(s))
        np.testing.assert_array_equal(env.state, s)


def test_clear_errors():
    env = msp.make("acrobot")
    with pytest.raises(msp.ResetNeeded, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(msp.InvalidAction, match=r"invalid action 3; valid actions are 0\.\.2"):
        env.step(3)
    with pytest.raises(msp.InvalidAction):
        env.step(-1)
    with pytest.raises(msp.InvalidAction):
        env.step(2**70)
    with pytest.raises(TypeError, match="integer"):
        env.step(1.0)
    with pytest.raises(TypeError):
        env.step(np.float32(1))
    with pytest.raises(TypeError):
        env.step("1")
    assert isinstance(msp.InvalidAction("x"), ValueError)
    with pytest.raises(msp.InvalidOption, match="unknown option 'nope'"):
        msp.make("acrobot", nope=1)
    with pytest.raises(msp.InvalidOption, match="max_steps"):
        msp.make("acrobot", max_steps=-1)
    with pytest.raises(msp.InvalidOption, match="width"):
        msp.make("mazebase-lightkey", width=100)
    with pytest.raises(msp.InvalidOption, match="goal_side"):
        msp.make("mazebase-lightkey", goal_side="left")
    with pytest.raises(msp.InvalidOption, match="sparse"):
        msp.make("acrobot", obs_mode="sparse")
    with pytest.raises(msp.InvalidOption, match="unknown environment"):
        msp.make("Pong-v5")
    with pytest.raises(TypeError):
        msp.make("acrobot", max_steps=[1])
    with pytest.raises(msp.InvalidOption):
        env.reset(options={"low": -0.2})
    with pytest.raises(ValueError):
        env.reset(seed=-3)
    with pytest.raises(TypeError):
        env.reset(seed=1.5)
    maze = msp.make("mazebase-lightkey")
    with pytest.raises(msp.ParseError, match=r"items\[0\]"):
        maze.load_items([{"type": "Dragon", "x": 0, "y": 0}])
    with pytest.raises(AttributeError):
        maze.state  # noqa: B018
    vec = msp.vector.make("acrobot", 3)
    with pytest.raises(msp.ResetNeeded):
        vec.step([0, 0, 0])
    vec.reset(seed=0)
    with pytest.raises(TypeError, match="integers"):
        vec.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        vec.step([0, 1])
    with pytest.raises(msp.InvalidAction, match=r"actions\[1\] = 7"):
        vec.step([0, 7, 0])
    with pytest.raises(ValueError):
        msp.vector.make("acrobot", 0)
    with pytest.raises(ValueError):
        msp.vector.make("acrobot", 2, num_threads=0)


def test_a_rejected_batch_steps_no_environment():
    vec = msp.vector.make("acrobot", 3, seed=0)
    before, _ = vec.reset()
    with pytest.raises(msp.InvalidAction):
        vec.step([1, 1, 5])
    ref = msp.vector.make("acrobot", 3, seed=0)
    ref.reset()
    np.testing.assert_array_equal(vec.step([1, 1, 1])[0], ref.step([1, 1, 1])[0])


def test_reentrant_use_is_refused():
    # An action whose conversion steps the same environment: the inner call must be refused
    # (the outer call holds the environment), deterministically.
    env = msp.make("cartpole")
    env.reset(seed=0)

    class Sneaky:
        def __index__(self):
            env.step(0)
            return 1

    with pytest.raises(msp.ConcurrentUseError, match="already in use"):
        env.step(Sneaky())

    class Closer:
        def __index__(self):
            env.close()
            return 1

    with pytest.raises(msp.ConcurrentUseError):
        env.step(Closer())
    assert not env.closed
    env.step(1)  # the environment is usable again

    vec = msp.vector.make("cartpole", 2, num_threads=2)
    vec.reset(seed=0)

    class SneakyArray:
        def __array__(self, dtype=None):
            vec.step([0, 0])
            return np.array([1, 1])

    with pytest.raises(msp.ConcurrentUseError):
        vec.step(SneakyArray())
    vec.step([1, 1])


def test_two_threads_stepping_one_vector_env():
    # Each step takes a while (256 MazeBase environments), with the GIL released: the second
    # thread's call gets ConcurrentUseError, never a torn step. Property: the final state is that
    # of exactly as many sequential steps as succeeded.
    n = 256
    vec = msp.vector.make("mazebase-lightkey", n, seed=1, num_threads=2, obs_mode="sparse")
    vec.reset()
    actions = np.full(n, 10, dtype=np.int64)  # up
    counts = {"ok": 0, "refused": 0}
    errors = []
    lock = threading.Lock()
    start = threading.Barrier(2)

    def worker():
        start.wait()
        for _ in range(200):
            try:
                vec.step(actions)
                with lock:
                    counts["ok"] += 1
            except msp.ConcurrentUseError:
                with lock:
                    counts["refused"] += 1
            except Exception as e:  # noqa: BLE001 - any other exception fails the test
                errors.append(e)

    threads = [threading.Thread(target=worker) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert counts["ok"] + counts["refused"] == 400 and counts["ok"] > 0
    ref = msp.vector.make("mazebase-lightkey", n, seed=1, obs_mode="sparse")
    ref.reset()
    for _ in range(counts["ok"]):
        want = ref.step(actions)[0]
    np.testing.assert_array_equal(vec.step(actions)[0], ref.step(actions)[0])
    del want


def test_fork_after_the_threads_started():
    vec = msp.vector.make("acrobot", 8, seed=5, num_threads=2)
    vec.reset()
    for _ in range(3):
        vec.step(np.ones(8, dtype=np.int64))
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: the pool's threads are gone; the environment must carry on
        code = 1
        try:
            os.close(read_end)
            out = [vec.step(np.full(8, 2, dtype=np.int64))[0] for _ in range(5)]
            os.write(write_end, np.stack(out).tobytes())
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)
    want = np.stack([vec.step(np.full(8, 2, dtype=np.int64))[0] for _ in range(5)])
    deadline = time.monotonic() + 60
    data, eof = b"", False
    while not eof and time.monotonic() < deadline:
        ready, _, _ = select.select([read_end], [], [], 1.0)
        if ready:
            chunk = os.read(read_end, 1 << 16)
            eof = not chunk
            data += chunk
    os.close(read_end)
    if not eof:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        pytest.fail("the forked child hung stepping the vector environment")
    _, status = os.waitpid(pid, 0)  # the pipe closed: the child has exited
    assert os.waitstatus_to_exitcode(status) == 0
    np.testing.assert_array_equal(np.frombuffer(data, dtype=np.float64).reshape(want.shape), want)
    vec.step(np.ones(8, dtype=np.int64))  # and the parent's threads still work


def test_fork_inside_a_step_is_refused_in_the_child():
    # The actions' __array__ forks while the step holds the environment: the parent's step goes on,
    # the child's is refused before any environment is touched, and the child's next step works.
    vec = msp.vector.make("cartpole", 4, seed=0, num_threads=2)
    vec.reset()
    forks = []

    class ForkingActions:
        def __array__(self, dtype=None):
            forks.append(os.fork())
            return np.ones(4, dtype=np.int64)

    try:
        vec.step(ForkingActions())
        outcome = "stepped"
    except BaseException as e:  # noqa: BLE001 - the child must reach os._exit whatever happens
        outcome = e
    if forks and forks[0] == 0:
        code = 3
        try:
            if isinstance(outcome, msp.EnvError) and "forked inside this call" in str(outcome):
                vec.step(np.ones(4, dtype=np.int64))
                code = 0
        finally:
            os._exit(code)
    assert outcome == "stepped"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        done, status = os.waitpid(forks[0], os.WNOHANG)
        if done:
            break
        time.sleep(0.05)
    else:
        os.kill(forks[0], 9)
        os.waitpid(forks[0], 0)
        pytest.fail("the forked child hung")
    assert os.waitstatus_to_exitcode(status) == 0


def test_step_on_an_object_that_is_not_an_environment():
    class NotInitialised(msp._msp.EnvCore):
        def __init__(self):  # never calls EnvCore.__init__: no C++ environment behind it
            pass

    with pytest.raises((TypeError, RuntimeError)):
        NotInitialised().step(0)
    with pytest.raises(TypeError):
        msp._msp.EnvCore.step(object(), 0)

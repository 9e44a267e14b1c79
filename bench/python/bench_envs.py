#!/usr/bin/python3
"""Steps per second of msp's Acrobot from Python, against numpy, in one run (docs/performance.md, "Python").

Measured, interleaved over --rounds rounds (medians reported):

  cpp            `msp bench --workload env-acrobot` (the C++ step + observation, random actions, cap 1000)
  msp.make       one env through msp.Env.step in a Python loop (the same work, cap 1000)
  msp.vector     N envs per msp.vector step (N = 1, 16, 256; 1 and 2 threads), next-step autoreset
  numpy loop     N numpy Acrobots, one env per call, the way gymnasium 1.0's SyncVectorEnv.step loops
                 (next-step autoreset, observations stacked into one array, results copied; no wrappers)
  gym 0.10.5 loop  the same loop over gym 0.10.5's own Acrobot step, operation for operation (np.append,
                 its rk4 with the output matrix, wrap/bound, the TimeLimit wrapper): the baseline issue 29
                 names ("a numpy port of gym 0.10.5's step")
  numpy batch    one numpy step over all N envs at once (arrays of shape (N,))

The numpy Acrobot is written here from the equations of docs/environments.md
("Acrobot-v1", the "book" dynamics with RK4 over dt = 0.2); it is checked
against msp's trajectory before anything is timed. It is a little leaner than
a literal port of gym 0.10.5 (no augmented state vector, no rk4 output
matrix), so the ratios against it are conservative; the literal port is
measured too (Gym0105Acrobot), and all three step functions are checked
against msp's trajectory before anything is timed.

Rates are steps per wall second and steps per CPU second (time.process_time,
all threads), robust to a loaded machine; ratios compare CPU-second rates
measured in the same run. Usage:

  PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_envs.py --msp build/bin/msp [--seconds 1] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import msp

PI = 3.141592653589793
DT = 0.2
L1, M1, M2, LC1, LC2, I1, I2, G = 1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 9.8
MAX_VEL_1, MAX_VEL_2 = 4 * PI, 9 * PI
TORQUE = np.array([-1.0, 0.0, 1.0])
CAP = 1000  # msp bench's env-acrobot cap


def derivs(th1, th2, dth1, dth2, a):
    """Acrobot's "book" dynamics (docs/environments.md); works on floats and on arrays."""
    c2 = np.cos(th2)
    s2 = np.sin(th2)
    d1 = M1 * LC1 ** 2 + M2 * (L1 ** 2 + LC2 ** 2 + 2 * L1 * LC2 * c2) + I1 + I2
    d2 = M2 * (LC2 ** 2 + L1 * LC2 * c2) + I2
    phi2 = M2 * LC2 * G * np.cos(th1 + th2 - PI / 2)
    phi1 = (-M2 * L1 * LC2 * dth2 ** 2 * s2 - 2 * M2 * L1 * LC2 * dth2 * dth1 * s2
            + (M1 * LC1 + M2 * L1) * G * np.cos(th1 - PI / 2) + phi2)
    ddth2 = (a + d2 / d1 * phi1 - M2 * L1 * LC2 * dth1 ** 2 * s2 - phi2) / (M2 * LC2 ** 2 + I2 - d2 ** 2 / d1)
    ddth1 = -(d2 * ddth2 + phi1) / d1
    return dth1, dth2, ddth1, ddth2


class NumpyAcrobot:
    """One Acrobot on a numpy state vector, stepped one call at a time (gym 0.10.5's structure)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)
        self.reset()

    def reset(self):
        self.state = self.rng.uniform(-0.1, 0.1, size=4)
        self.steps = 0
        return self.obs()

    def obs(self):
        s = self.state
        return np.array([np.cos(s[0]), np.sin(s[0]), np.cos(s[1]), np.sin(s[1]), s[2], s[3]])

    def step(self, action):
        a = TORQUE[action]
        s = self.state
        f = lambda y: np.asarray(derivs(y[0], y[1], y[2], y[3], a))  # noqa: E731
        k1 = f(s)
        k2 = f(s + DT / 2 * k1)
        k3 = f(s + DT / 2 * k2)
        k4 = f(s + DT * k3)
        ns = s + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        for i in (0, 1):
            while ns[i] > PI:
                ns[i] -= 2 * PI
            while ns[i] < -PI:
                ns[i] += 2 * PI
        ns[2] = min(max(ns[2], -MAX_VEL_1), MAX_VEL_1)
        ns[3] = min(max(ns[3], -MAX_VEL_2), MAX_VEL_2)
        self.state = ns
        self.steps += 1
        terminal = bool(-np.cos(ns[0]) - np.cos(ns[1] + ns[0]) > 1.0)
        return self.obs(), (0.0 if terminal else -1.0), terminal, self.steps >= CAP, {}


def _wrap_0105(x, m, big_m):
    """gym 0.10.5's `wrap`: shift x by the period until m <= x <= M."""
    diff = big_m - m
    while x > big_m:
        x = x - diff
    while x < m:
        x = x + diff
    return x


def _bound_0105(x, m, big_m):
    """gym 0.10.5's `bound`: clip x into [m, M] with Python's min and max."""
    return min(max(x, m), big_m)


def _rk4_0105(derivs_fn, y0, t):
    """gym 0.10.5's `rk4`: the output matrix of every sample time, one RK4 step between each pair."""
    yout = np.zeros((len(t), len(y0)), np.float64)
    yout[0] = y0
    for i in np.arange(len(t) - 1):
        thist = t[i]
        dt = t[i + 1] - thist
        dt2 = dt / 2.0
        y0 = yout[i]
        k1 = np.asarray(derivs_fn(y0, thist))
        k2 = np.asarray(derivs_fn(y0 + dt2 * k1, thist + dt2))
        k3 = np.asarray(derivs_fn(y0 + dt2 * k2, thist + dt2))
        k4 = np.asarray(derivs_fn(y0 + dt * k3, thist + dt))
        yout[i + 1] = y0 + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return yout


class Gym0105Acrobot:
    """Acrobot-v1 with the step of gym 0.10.5 operation for operation, behind its TimeLimit wrapper.

    The structure the issue's "about 140 us a step" refers to: the state augmented with the torque
    by np.append, gym's rk4 with its output matrix over t = [0, dt], the derivative returned as a
    5-tuple read from the augmented array, wrap and bound on Python scalars, the observation built
    by np.array, and TimeLimit's step counter and clock (gym.make("Acrobot-v1") returned
    TimeLimit(AcrobotEnv)). The cap is msp bench's 1000, not gym's 500, so that every cell does the
    same work. Written for this benchmark from gym 0.10.5's acrobot.py and time_limit.py.
    """

    AVAIL_TORQUE = [-1.0, 0.0, +1]

    def __init__(self, seed: int):
        self.np_random = np.random.RandomState(seed)
        self.state = None
        self._elapsed_steps = 0
        self._episode_started_at = None
        self._max_episode_steps = CAP
        self._max_episode_seconds = None
        self.reset()

    def reset(self):
        self._episode_started_at = time.time()
        self._elapsed_steps = 0
        self.state = self.np_random.uniform(low=-0.1, high=0.1, size=(4,))
        return self._get_ob()

    def _get_ob(self):
        s = self.state
        return np.array([np.cos(s[0]), np.sin(s[0]), np.cos(s[1]), np.sin(s[1]), s[2], s[3]])

    def _terminal(self):
        s = self.state
        return bool(-np.cos(s[0]) - np.cos(s[1] + s[0]) > 1.)

    def _dsdt(self, s_augmented, t):
        a = s_augmented[-1]
        s = s_augmented[:-1]
        theta1, theta2, dtheta1, dtheta2 = s[0], s[1], s[2], s[3]
        d1 = M1 * LC1 ** 2 + M2 * (L1 ** 2 + LC2 ** 2 + 2 * L1 * LC2 * np.cos(theta2)) + I1 + I2
        d2 = M2 * (LC2 ** 2 + L1 * LC2 * np.cos(theta2)) + I2
        phi2 = M2 * LC2 * G * np.cos(theta1 + theta2 - np.pi / 2.)
        phi1 = (- M2 * L1 * LC2 * dtheta2 ** 2 * np.sin(theta2)
                - 2 * M2 * L1 * LC2 * dtheta2 * dtheta1 * np.sin(theta2)
                + (M1 * LC1 + M2 * L1) * G * np.cos(theta1 - np.pi / 2) + phi2)
        ddtheta2 = ((a + d2 / d1 * phi1 - M2 * L1 * LC2 * dtheta1 ** 2 * np.sin(theta2) - phi2)
                    / (M2 * LC2 ** 2 + I2 - d2 ** 2 / d1))
        ddtheta1 = -(d2 * ddtheta2 + phi1) / d1
        return (dtheta1, dtheta2, ddtheta1, ddtheta2, 0.)

    def _env_step(self, a):
        s = self.state
        torque = self.AVAIL_TORQUE[a]
        s_augmented = np.append(s, torque)
        ns = _rk4_0105(self._dsdt, s_augmented, [0, DT])
        ns = ns[-1]
        ns = ns[:4]
        ns[0] = _wrap_0105(ns[0], -np.pi, np.pi)
        ns[1] = _wrap_0105(ns[1], -np.pi, np.pi)
        ns[2] = _bound_0105(ns[2], -MAX_VEL_1, MAX_VEL_1)
        ns[3] = _bound_0105(ns[3], -MAX_VEL_2, MAX_VEL_2)
        self.state = ns
        terminal = self._terminal()
        reward = -1. if not terminal else 0.
        return (self._get_ob(), reward, terminal, {})

    def step(self, action):
        """TimeLimit.step of gym 0.10.5, reporting the cap as truncated (gymnasium's split)."""
        assert self._episode_started_at is not None, "Cannot call env.step() before calling reset()"
        observation, reward, done, info = self._env_step(action)
        self._elapsed_steps += 1
        return observation, reward, done, self._past_limit(), info

    def _past_limit(self):
        if self._max_episode_steps is not None and self._max_episode_steps <= self._elapsed_steps:
            return True
        if self._max_episode_seconds is not None and self._max_episode_seconds <= time.time() - self._episode_started_at:
            return True
        return False


class NumpyAcrobotBatch:
    """N Acrobots as arrays of shape (N,), stepped all at once, next-step autoreset."""

    def __init__(self, n: int, seed: int):
        self.rng = np.random.default_rng(seed)
        self.s = self.rng.uniform(-0.1, 0.1, size=(4, n))
        self.steps = np.zeros(n, dtype=np.int64)
        self.done = np.zeros(n, dtype=bool)

    def step(self, actions):
        s = self.s
        a = TORQUE[actions]
        k1 = np.array(derivs(*s, a))
        k2 = np.array(derivs(*(s + DT / 2 * k1), a))
        k3 = np.array(derivs(*(s + DT / 2 * k2), a))
        k4 = np.array(derivs(*(s + DT * k3), a))
        ns = s + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        for i in (0, 1):
            while (m := ns[i] > PI).any():
                ns[i][m] -= 2 * PI
            while (m := ns[i] < -PI).any():
                ns[i][m] += 2 * PI
        np.clip(ns[2], -MAX_VEL_1, MAX_VEL_1, out=ns[2])
        np.clip(ns[3], -MAX_VEL_2, MAX_VEL_2, out=ns[3])
        self.steps += 1
        terminal = -np.cos(ns[0]) - np.cos(ns[1] + ns[0]) > 1.0
        reward = np.where(terminal, 0.0, -1.0)
        truncated = self.steps >= CAP
        # next-step autoreset: the environments that ended last step start over instead
        if self.done.any():
            k = int(self.done.sum())
            ns[:, self.done] = self.rng.uniform(-0.1, 0.1, size=(4, k))
            self.steps[self.done] = 0
            reward[self.done] = 0.0
            terminal[self.done] = False
            truncated[self.done] = False
        self.s = ns
        self.done = terminal | truncated
        obs = np.stack([np.cos(ns[0]), np.sin(ns[0]), np.cos(ns[1]), np.sin(ns[1]), ns[2], ns[3]], axis=1)
        return obs, reward, terminal, truncated, {}


def check_numpy_matches_msp():
    """The numpy step is msp's step (up to numpy's last-bit libm differences)."""
    env = msp.make("acrobot", max_steps=0)
    ref = NumpyAcrobot(0)
    gym = Gym0105Acrobot(0)
    batch = NumpyAcrobotBatch(1, 0)
    start = [0.05, -0.08, 0.3, -0.2]
    env.state = start
    ref.state = np.array(start)
    gym.state = np.array(start)
    batch.s = np.array(start).reshape(4, 1)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(200):
        a = int(rng.integers(3))
        o1 = env.step(a)[0]
        o2 = ref.step(a)[0]
        o3 = batch.step(np.array([a]))[0][0]
        o4 = gym.step(a)[0]
        worst = max(worst, *(float(np.max(np.abs(o1 - o))) for o in (o2, o3, o4)))
    if not worst < 1e-6:
        sys.exit(f"bench_envs: the numpy Acrobot departs from msp's by {worst:g}; not the same step")
    return worst


def measure(call, steps_per_call: int, seconds: float) -> dict:
    call()  # warm-up
    w0, c0 = time.perf_counter(), time.process_time()
    steps = 0
    while time.perf_counter() - w0 < seconds:
        call()
        steps += steps_per_call
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return {"steps_per_s": steps / wall, "steps_per_cpu_s": steps / cpu}


def cpp_rate(msp_binary: str, seconds: float) -> dict:
    out = subprocess.run([msp_binary, "bench", "--workload", "env-acrobot", "--seconds", str(seconds), "--warmup",
                          "0.2", "--json"], check=True, capture_output=True, text=True).stdout
    rec = json.loads(out)
    return {"steps_per_s": rec["steps_per_s"], "steps_per_cpu_s": rec["steps_per_cpu_s"]}


def scalar_loop():
    env = msp.make("acrobot", max_steps=CAP)
    env.reset(seed=1)
    actions = np.random.default_rng(1).integers(3, size=4096).tolist()
    step, reset = env.step, env.reset

    def cycle():
        for a in actions:
            r = step(a)
            if r[2] or r[3]:
                reset()
    return cycle, len(actions)


def vector_loop(n: int, threads: int):
    vec = msp.vector.make("acrobot", n, seed=1, num_threads=threads, max_steps=CAP)
    vec.reset()
    pool = [np.random.default_rng(i).integers(3, size=n) for i in range(64)]

    def cycle():
        for actions in pool:
            vec.step(actions)
    return cycle, 64 * n


def numpy_loop(n: int, env_class=None):
    envs = [(env_class or NumpyAcrobot)(i) for i in range(n)]
    rng = np.random.default_rng(2)
    calls = max(1, 256 // n)
    pool = [rng.integers(3, size=n).tolist() for _ in range(calls)]
    done = [False] * n
    obs_out = np.zeros((n, 6))
    rewards = np.zeros(n)
    terms = np.zeros(n, dtype=bool)
    truncs = np.zeros(n, dtype=bool)

    def cycle():
        # gymnasium 1.0's SyncVectorEnv.step: one env per call with next-step autoreset, the
        # observations concatenated into one array, the results copied out (no wrappers here).
        for actions in pool:
            observations = []
            for i, env in enumerate(envs):
                if done[i]:
                    o = env.reset()
                    rewards[i], terms[i], truncs[i] = 0.0, False, False
                else:
                    o, rewards[i], terms[i], truncs[i], _ = env.step(actions[i])
                observations.append(o)
                done[i] = bool(terms[i] or truncs[i])
            np.stack(observations, out=obs_out)
            obs_out.copy(), rewards.copy(), terms.copy(), truncs.copy()
    return cycle, calls * n


def numpy_batch(n: int):
    batch = NumpyAcrobotBatch(n, 3)
    rng = np.random.default_rng(3)
    calls = max(1, 4096 // n)
    pool = [rng.integers(3, size=n) for _ in range(min(calls, 64))]

    def cycle():
        for k in range(calls):
            batch.step(pool[k % len(pool)])
    return cycle, calls * n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--msp", required=True, help="the msp binary (build/bin/msp)")
    parser.add_argument("--seconds", type=float, default=1.0, help="measured wall seconds per cell and round")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds; medians are reported")
    parser.add_argument("--sizes", default="1,16,256", help="vector sizes N")
    parser.add_argument("--json", help="also write every cell's medians to this file")
    args = parser.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")]

    worst = check_numpy_matches_msp()
    cells: dict[str, tuple] = {"cpp": ("cpp", None), "msp.make": scalar_loop()}
    for n in sizes:
        for t in (1, 2):
            cells[f"msp.vector N={n} threads={t}"] = vector_loop(n, t)
    for n in sizes:
        cells[f"numpy loop N={n}"] = numpy_loop(n)
        cells[f"gym 0.10.5 loop N={n}"] = numpy_loop(n, Gym0105Acrobot)
        cells[f"numpy batch N={n}"] = numpy_batch(n)

    results: dict[str, list[dict]] = {k: [] for k in cells}
    for _ in range(args.rounds):
        for name, (call, steps) in cells.items():
            if name == "cpp":
                results[name].append(cpp_rate(args.msp, max(args.seconds, 1.0)))
            else:
                results[name].append(measure(call, steps, args.seconds))
    med = {k: {m: statistics.median(r[m] for r in v) for m in ("steps_per_s", "steps_per_cpu_s")}
           for k, v in results.items()}

    load = os.getloadavg()[0]
    print(f"msp {msp.__version__}, numpy {np.__version__}, Python {sys.version.split()[0]}; "
          f"{args.rounds} rounds x {args.seconds} s, medians; load average {load:.1f}; "
          f"numpy vs msp trajectory: worst |diff| {worst:.1e} over 200 steps")
    base = med["numpy loop N=1"]["steps_per_cpu_s"]
    print("| what | steps/s | steps per CPU-s | per CPU-s vs numpy loop N=1 |")
    print("|---|---:|---:|---:|")
    for k, v in med.items():
        print(f"| {k} | {v['steps_per_s']:,.0f} | {v['steps_per_cpu_s']:,.0f} | {v['steps_per_cpu_s'] / base:,.1f}x |")
    py_vs_cpp = med["msp.make"]["steps_per_cpu_s"] / med["cpp"]["steps_per_cpu_s"]
    print(f"one step through msp.Env.step / the C++ step (per CPU-s): {py_vs_cpp:.2f} "
          f"(the Python step takes {1 / py_vs_cpp:.2f}x the C++ step's time; goal: within 2x)")
    if 256 in sizes:
        big = max(med[f"msp.vector N=256 threads={t}"]["steps_per_cpu_s"] for t in (1, 2))
        for base_name in ("gym 0.10.5 loop N=256", "numpy loop N=256"):
            loop = med[base_name]["steps_per_cpu_s"]
            print(f"msp.vector N=256 (best of 1-2 threads) / {base_name}, per CPU-s: {big / loop:,.0f}x "
                  f"(goal: at least 200x); the C++ step alone / it: "
                  f"{med['cpp']['steps_per_cpu_s'] / loop:,.0f}x")
        gym_us = 1e6 / med["gym 0.10.5 loop N=1"]["steps_per_cpu_s"]
        print(f"one gym 0.10.5 step in the one-env loop: {gym_us:.1f} us of CPU")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"medians": med, "rounds": results, "load_1m": load, "numpy_worst_diff": worst}, f, indent=1)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""PyTorch speed anchor for `msp bench` (docs/performance.md, "The anchors").

Runs the work of one `msp bench` trainer workload the way the paper's
reference code (PyTorch 0.3.1, arXiv 1805.11016) does it: a batch-1 forward
per environment step on a dense input, Categorical sampling, the graph of
every step kept until the batch's one backward and Adam step. One process is
one measurement; it prints ONE JSON line in msp bench's units (steps_per_s,
steps_per_cpu_s, ...).

  --workload acrobot-target  Acrobot, x = [s ; 0] (12 wide), F = 10, 3 actions, batch 1, cap 1000
  --workload maze-target     LightKey-sized grid, x = [s ; 0] (15,600 wide), F = 50, 11 actions,
                             batch 256, cap 50
  --workload maze-memory     the self-play loop: 256 self-play episodes (Alice with an LSTM memory,
                             12 actions, Bob 11), both updates, then 4 x (256 target episodes +
                             Bob's update); t_max 80, target cap 50

`--set KEY=VALUE` (repeatable) overrides one of the workload's sizes with
msp's key and meaning, after the workload's own values and in order (a later
pair of the same key wins), as `msp bench --set` does: batch_size,
network.features, target_max_steps, and for maze-memory selfplay.t_max and
schedule.target_ratio; each value a positive integer. Any other key, a
malformed pair, a bad value or a key the workload does not have exits 2 with
one line naming it. The JSON line records the overrides as "set".

`--describe` prints the resolved workload as JSON without importing torch
(scripts/check-anchors.sh uses it). bench/anchors/libtorch_anchor.cpp is the
same program in C++.
"""
import argparse
import json
import math
import os
import resource
import sys
import time

WORKLOADS = ("acrobot-target", "maze-target", "maze-memory")

# The paper preset of msp (docs/selfplay.md, "Configuration fields").
GAMMA = 0.99
CRITIC_LAMBDA = 0.1
LR = 1e-3
REWARD_SCALE = 0.1


def workload_spec(name):
    """The workload's shape, as msp bench's workload_config sets it."""
    if name == "acrobot-target":
        return {"env": "acrobot", "obs_dim": 6, "actions": 3, "features": 10, "batch": 1,
                "target_cap": 1000, "selfplay": False}
    if name == "maze-target":
        return {"env": "maze", "obs_dim": 7800, "actions": 11, "features": 50, "batch": 256,
                "target_cap": 50, "selfplay": False}
    return {"env": "maze", "obs_dim": 7800, "actions": 11, "features": 50, "batch": 256,
            "target_cap": 50, "selfplay": True, "t_max": 80, "target_ratio": 4}


# Note [the anchors' --set]
# The keys of msp's configuration (selfplay/config.cpp, `msp train
# --list-keys`) that the anchors' workloads have, mapped to the field of
# workload_spec they set. Every one is an integer that must be at least 1
# (msp's Config::validate; network.features also at most 100000, and the
# alternate schedule of maze-memory wants a target_ratio of at least 1);
# the anchors cap the others at 2^31 - 1, the C++ anchor's int. A key msp
# has but the anchors do not model (memory.grad, env, ...) is refused rather
# than ignored, so that a cell measured side by side is the same work on
# both sides. libtorch_anchor.cpp's kSetKeys is the same table.
SET_KEYS = {
    "batch_size": "batch",
    "network.features": "features",
    "target_max_steps": "target_cap",
    "selfplay.t_max": "t_max",
    "schedule.target_ratio": "target_ratio",
}
SET_MAX = {"network.features": 100000}
INT_MAX = 2 ** 31 - 1


def set_error(pair, what):
    """One line naming the pair and what is wrong with it; exit code 2, as msp bench."""
    sys.stderr.write(f"pytorch_anchor: --set {pair}: {what}\n")
    sys.exit(2)


def apply_sets(name, spec, pairs):
    """Applies `--set KEY=VALUE` pairs to `spec` in order (the last of a key
    wins); returns the overrides as {key: value}, sorted by key."""
    sets = {}
    for pair in pairs:
        key, eq, text = pair.partition("=")
        if not eq or not key:
            set_error(repr(pair), "expected KEY=VALUE")
        if key not in SET_KEYS:
            set_error(pair, f"the anchors do not model {key} (they take {', '.join(SET_KEYS)})")
        field = SET_KEYS[key]
        if field not in spec:
            set_error(pair, f"{key} does not apply to {name} (it has no self-play; only maze-memory does)")
        if len(text) >= 2 and text[0] == text[-1] == '"':
            text = text[1:-1]  # quotes optional, as msp's --set
        digits = text[1:] if text.startswith("-") else text
        if not (digits.isascii() and digits.isdigit()):
            set_error(pair, f"{key}: '{text}' is not an integer")
        value = int(text)
        top = SET_MAX.get(key, INT_MAX)
        if not 1 <= value <= top:
            set_error(pair, f"{key}: {text} must lie in [1, {top}]")
        spec[field] = value
        sets[key] = value
    return dict(sorted(sets.items()))


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workload", "-w", choices=WORKLOADS, required=True)
    ap.add_argument("--mode", choices=("train", "infer"), default="train",
                    help="train: rollouts + updates; infer: rollouts only, under no_grad")
    ap.add_argument("--seconds", type=float, default=10.0, help="minimum measured wall time (whole cycles)")
    ap.add_argument("--warmup", type=float, default=1.0,
                    help="warm-up wall time, whole cycles, at least one (not measured)")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch.set_num_threads(N) (intra-op threads; 0 = library default)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="sets",
                    help="override one of the workload's sizes with msp's key (repeatable): batch_size, "
                         "network.features, target_max_steps; selfplay.t_max, schedule.target_ratio (maze-memory)")
    ap.add_argument("--describe", action="store_true",
                    help="print the resolved workload as JSON and exit (no torch needed)")
    args = ap.parse_args(argv)
    if not (0.0 <= args.seconds <= 1e6) or not (0.0 <= args.warmup <= 1e6):
        ap.error("--seconds and --warmup must lie in [0, 1e6]")
    if not (0 <= args.threads <= 256):
        ap.error("--threads must lie in [0, 256]")
    return args


# --------------------------------------------------------------------------
# Environments (pure Python, as the reference's environments are)
# --------------------------------------------------------------------------
class Acrobot:
    """gym's Acrobot-v1 physics ("book" equations), one RK4 step of 0.2 s per action."""
    DT = 0.2
    MAX_VEL_1 = 4.0 * math.pi
    MAX_VEL_2 = 9.0 * math.pi
    TORQUE = (-1.0, 0.0, 1.0)
    # Link lengths, masses, centres of mass, inertias: all 1.0 / 0.5 as gym.
    L1, M1, M2, LC1, LC2, I1, I2, G = 1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 9.8

    def __init__(self, rng):
        self.rng = rng
        self.s = [0.0, 0.0, 0.0, 0.0]

    def reset(self):
        self.s = [self.rng.uniform(-0.1, 0.1) for _ in range(4)]

    def observe(self):
        t1, t2, w1, w2 = self.s
        return [math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2), w1, w2]

    def _derivative(self, s, tau):
        t1, t2, w1, w2 = s
        m1, m2, l1, lc1, lc2, i1, i2, g = self.M1, self.M2, self.L1, self.LC1, self.LC2, self.I1, self.I2, self.G
        d1 = m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * math.cos(t2)) + i1 + i2
        d2 = m2 * (lc2 ** 2 + l1 * lc2 * math.cos(t2)) + i2
        phi2 = m2 * lc2 * g * math.cos(t1 + t2 - math.pi / 2)
        phi1 = (-m2 * l1 * lc2 * w2 ** 2 * math.sin(t2) - 2 * m2 * l1 * lc2 * w2 * w1 * math.sin(t2)
                + (m1 * lc1 + m2 * l1) * g * math.cos(t1 - math.pi / 2) + phi2)
        a2 = (tau + d2 / d1 * phi1 - m2 * l1 * lc2 * w1 ** 2 * math.sin(t2) - phi2) / (m2 * lc2 ** 2 + i2 - d2 ** 2 / d1)
        a1 = -(d2 * a2 + phi1) / d1
        return [w1, w2, a1, a2]

    def step(self, action):
        """Returns (reward, terminal)."""
        tau, h, s = self.TORQUE[action], self.DT, self.s
        k1 = self._derivative(s, tau)
        k2 = self._derivative([x + h / 2 * k for x, k in zip(s, k1)], tau)
        k3 = self._derivative([x + h / 2 * k for x, k in zip(s, k2)], tau)
        k4 = self._derivative([x + h * k for x, k in zip(s, k3)], tau)
        n = [x + h / 6 * (a + 2 * b + 2 * c + d) for x, a, b, c, d in zip(s, k1, k2, k3, k4)]
        n[0] = (n[0] + math.pi) % (2 * math.pi) - math.pi
        n[1] = (n[1] + math.pi) % (2 * math.pi) - math.pi
        n[2] = min(max(n[2], -self.MAX_VEL_1), self.MAX_VEL_1)
        n[3] = min(max(n[3], -self.MAX_VEL_2), self.MAX_VEL_2)
        self.s = n
        terminal = -math.cos(n[0]) - math.cos(n[1] + n[0]) > 1.0
        return (0.0 if terminal else -1.0), terminal


class GridMaze:
    """A grid of LightKey's size (docs/performance.md, "The anchors"): 10 x 10
    cells x 78 channels, one agent and 39 items, so 40 ones per state as a
    LightKey state has. Actions 0-3 move the agent, 4-9 change the channel of
    one item, 10 passes; reaching the goal item's cell ends the episode with
    +1, every other step costs 0.1. Only the shapes and the per-step work
    matter for speed."""
    SIDE = 10
    CHANNELS = 78
    DIM = SIDE * SIDE * CHANNELS  # 7800
    ITEMS = 39                    # item 0 is the goal
    AGENT_CH, GOAL_CH = 0, 1

    def __init__(self, rng):
        self.rng = rng
        self.t = 0

    def reset(self):
        cells = self.SIDE * self.SIDE
        self.agent = self.rng.randrange(cells)
        self.goal = self.rng.randrange(cells)
        while self.goal == self.agent:
            self.goal = self.rng.randrange(cells)
        self.items = [[self.goal, self.GOAL_CH]]
        self.items += [[self.rng.randrange(cells), self.rng.randrange(2, self.CHANNELS)] for _ in range(self.ITEMS - 1)]
        self.t = 0

    def observe(self):
        """The indices of the state's ones (cell * 78 + channel)."""
        return [self.agent * self.CHANNELS + self.AGENT_CH] + [c * self.CHANNELS + ch for c, ch in self.items]

    def snapshot(self):
        return (self.agent, [list(i) for i in self.items], self.t)

    def restore(self, snap):
        self.agent, items, self.t = snap
        self.items = [list(i) for i in items]

    def step(self, action):
        y, x = divmod(self.agent, self.SIDE)
        if action == 0:
            y = max(y - 1, 0)
        elif action == 1:
            y = min(y + 1, self.SIDE - 1)
        elif action == 2:
            x = max(x - 1, 0)
        elif action == 3:
            x = min(x + 1, self.SIDE - 1)
        elif action < 10:
            item = self.items[1 + (action + self.t) % (self.ITEMS - 1)]
            item[1] = 2 + (item[1] - 1) % (self.CHANNELS - 2)
        self.agent = y * self.SIDE + x
        self.t += 1
        if self.agent == self.goal:
            return 1.0, True
        return -0.1, False


def main(argv):
    args = parse_args(argv)
    spec = workload_spec(args.workload)
    sets = apply_sets(args.workload, spec, args.sets)
    if args.describe:
        print(json.dumps({"impl": "pytorch", "workload": args.workload, "mode": args.mode,
                          "seconds": args.seconds, "warmup_s": args.warmup, "threads": args.threads,
                          "seed": args.seed, **spec, "set": sets}))
        return 0

    import random

    import numpy as np
    import torch
    import torch.nn as nn
    import torch.nn.functional as F
    from torch.distributions import Categorical

    # PyTorch 0.3.1 (the reference code's) had no argument validation in its
    # distributions; 1.13 validates by default, Python-side work the reference
    # never did.
    torch.distributions.Distribution.set_default_validate_args(False)
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    env_rng = random.Random(args.seed)

    D, F_, A = spec["obs_dim"], spec["features"], spec["actions"]
    dense_env = spec["env"] == "acrobot"

    class Net(nn.Module):
        """features -> relu -> [h ; m] -> actor, critic (docs/selfplay.md's agent)."""

        def __init__(self, actions, memory):
            super().__init__()
            self.features = nn.Linear(2 * D, F_)
            width = 2 * F_ if memory else F_
            self.actor = nn.Linear(width, actions)
            self.critic = nn.Linear(width, 1)

        def forward(self, x, m=None):
            h = F.relu(self.features(x))
            if m is not None:
                h = torch.cat([h, m], 1)
            return self.actor(h), self.critic(h)

    def make_input(s, g):
        """The dense [1 x 2D] input [s ; g]; g None = zeros (target episodes)."""
        if dense_env:
            x = np.zeros(2 * D, dtype=np.float32)
            x[:D] = s
            if g is not None:
                x[D:] = g
        else:
            x = np.zeros(2 * D, dtype=np.float32)
            x[s] = 1.0
            if g is not None:
                x[np.asarray(g) + D] = 1.0
        return torch.from_numpy(x).view(1, 2 * D)

    def act(net, s, g, m, train, trace):
        logits, v = net(make_input(s, g), m)
        dist = Categorical(probs=F.softmax(logits, dim=-1))
        a = dist.sample()
        if train:
            trace.append((dist.log_prob(a), v))
        return int(a.item())

    def episode_loss(trace, rewards):
        """actor + lambda * critic of one episode (returns not normalised: the paper preset)."""
        g, returns = 0.0, []
        for r in reversed(rewards):
            g = r + GAMMA * g
            returns.append(g)
        returns.reverse()
        ret = torch.tensor(returns, dtype=torch.float32)
        logp = torch.cat([lp for lp, _ in trace])
        v = torch.cat([v for _, v in trace]).view(-1)
        actor = -(logp * (ret - v.detach())).sum()
        critic = F.smooth_l1_loss(v, ret, reduction="sum")
        return actor + CRITIC_LAMBDA * critic

    class Learner:
        """One agent: its network, its optimizer and the loss of the current batch."""

        def __init__(self, actions, memory):
            self.net = Net(actions, memory)
            self.opt = torch.optim.Adam(self.net.parameters(), lr=LR)
            self.loss = None

        def add(self, trace, rewards):
            if not rewards:
                return
            loss = episode_loss(trace, rewards)
            self.loss = loss if self.loss is None else self.loss + loss

        def update(self, batch):
            if self.loss is None:
                return
            self.opt.zero_grad(set_to_none=True)
            (self.loss / batch).backward()
            self.opt.step()
            self.loss = None

    env = Acrobot(env_rng) if dense_env else GridMaze(env_rng)
    bob = Learner(A, False)
    selfplay = spec["selfplay"]
    if selfplay:
        alice = Learner(A + 1, True)  # + STOP, last
        lstm = nn.LSTMCell(F_, F_)
        memory = [torch.zeros(1, F_), torch.zeros(1, F_)]  # (h, c): the summary is h
    train = args.mode == "train"
    B = spec["batch"]

    def target_episode():
        env.reset()
        s = env.observe()
        trace, rewards = [], []
        while len(rewards) < spec["target_cap"]:
            a = act(bob.net, s, None, None, train, trace)
            r, done = env.step(a)
            rewards.append(r)
            s = env.observe()
            if done:
                break
        if train:
            bob.add(trace, rewards)
        return len(rewards)

    def selfplay_episode():
        """Repeat mode (docs/selfplay.md): Alice until STOP or t_max, Bob from s0 towards sT."""
        t_max, stop = spec["t_max"], A
        env.reset()
        s0 = env.observe()
        start = env.snapshot()
        m = memory[0]
        alice_trace, bob_trace = [], []
        s, tA, steps = s0, 0, 0
        while tA < t_max:
            a = act(alice.net, s, s0, m, train, alice_trace)
            tA += 1
            if a == stop:
                break
            env.step(a)
            steps += 1
            s = env.observe()
        sT = s
        env.restore(start)
        s, tB = env.observe(), 0
        while s != sT and tA + tB < t_max:
            a = act(bob.net, s, sT, None, train, bob_trace)
            tB += 1
            env.step(a)
            steps += 1
            s = env.observe()
        if train:
            alice.add(alice_trace, [0.0] * (tA - 1) + [REWARD_SCALE * max(0, tB - tA)])
            bob.add(bob_trace, [0.0] * (tB - 1) + [-REWARD_SCALE * tB] if tB > 0 else [])
        with torch.no_grad():  # memory.grad = detach: the summary is a constant
            e = F.relu(alice.net.features(make_input(s0, sT)))
            memory[0], memory[1] = lstm(e, (memory[0], memory[1]))
        return steps

    def cycle():
        """One cycle of msp bench (docs/performance.md); returns its environment steps."""
        steps = 0
        with torch.set_grad_enabled(train):
            if selfplay:
                for _ in range(B):
                    steps += selfplay_episode()
                if train:
                    alice.update(B)
                    bob.update(B)
                for _ in range(spec["target_ratio"]):
                    for _ in range(B):
                        steps += target_episode()
                    if train:
                        bob.update(B)
            else:
                for _ in range(B):
                    steps += target_episode()
                if train:
                    bob.update(B)
        return steps

    t0 = time.perf_counter()
    while True:  # warm-up: whole cycles, at least one
        cycle()
        if time.perf_counter() - t0 >= args.warmup:
            break
    steps = cycles = 0
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    while True:
        steps += cycle()
        cycles += 1
        elapsed = time.perf_counter() - t0
        if elapsed >= args.seconds:
            break
    cpu = time.process_time() - cpu0

    print(json.dumps({
        "impl": "pytorch", "version": torch.__version__, "workload": args.workload, "mode": args.mode,
        "steps_per_s": round(steps / elapsed, 1), "ms_per_step": 1000.0 * elapsed / steps,
        "steps": steps, "cycles": cycles, "elapsed_s": round(elapsed, 4), "threads": torch.get_num_threads(),
        "seed": args.seed, "warmup_s": args.warmup, "cpu_s": round(cpu, 4),
        "steps_per_cpu_s": round(steps / cpu, 1) if cpu > 0 else 0.0,
        "max_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
        "loadavg_1m": round(os.getloadavg()[0], 2),
        "ld_library_path": os.environ.get("LD_LIBRARY_PATH", ""), "set": sets,
    }))
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

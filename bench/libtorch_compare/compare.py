#!/usr/bin/python3
"""The LibTorch comparison's driver (docs/performance.md, "Against LibTorch 1.13").

Runs msp_step and torch_step (this folder; run.sh builds them) interleaved in
one run: every round runs each model once per implementation, the order of
the two implementations alternating from round to round, each run a process
of its own (warm-up steps untimed, then the timed steps). Both get an
environment without GLIBC_TUNABLES and MSP_MALLOC, so msp is tuned by its
start-up (no allocator call in the user's code) and LibTorch runs over
glibc's defaults. Prints a Markdown table of the CPU time per step (the
median over the rounds; each round's value in brackets) and the ratio, with
the date, the commit and the load average; --jsonl keeps every run's line.

  bench/libtorch_compare/compare.py --msp-step BIN --torch-step BIN [--rounds N] [--jsonl FILE]
"""

import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys

MODELS = [
    # (name, label, timed steps per process)
    ("mlp64", "2-64-2 tanh MLP, batch 256", 3000),
    ("mlp512", "2-512-2 tanh MLP, batch 256", 500),
    ("lstm", "LSTM(1, 64) + Linear(64, 17), 16 steps, batch 64", 100),
]
WARMUP = 20


def run_one(binary, model, steps, env):
    """One process: its JSON line as a dict; exits on a failed run."""
    out = subprocess.run([binary, "--model", model, "--steps", str(steps), "--warmup", str(WARMUP)],
                         env=env, check=False, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"compare.py: {binary} --model {model} failed ({out.returncode}): {out.stderr.strip()}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def check_line(line):
    """What the comparison promises: msp tuned at start, LibTorch on 1 thread."""
    if line["impl"] == "msp" and line.get("allocator_at_start") != "applied":
        sys.exit(f"compare.py: msp's start-up tuning was not applied: {line}")
    if line["impl"] == "libtorch" and line.get("torch_threads") != 1:
        sys.exit(f"compare.py: LibTorch did not run on 1 thread: {line}")


def fmt_us(x):
    return f"{x:,.0f}" if x >= 100 else f"{x:.1f}"


def commit_of_repo():
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        return subprocess.run(["git", "-C", here, "rev-parse", "--short", "HEAD"], check=True,
                              capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--msp-step", required=True)
    ap.add_argument("--torch-step", required=True)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--jsonl", help="append every run's JSON line to this file")
    args = ap.parse_args()
    if args.rounds < 1:
        sys.exit("compare.py: --rounds wants at least 1")

    env = {k: v for k, v in os.environ.items() if k not in ("GLIBC_TUNABLES", "MSP_MALLOC")}
    impls = [("msp", args.msp_step), ("libtorch", args.torch_step)]
    start = datetime.datetime.now(datetime.timezone.utc)
    load_start = os.getloadavg()
    cpu = {(m, i): [] for m, _, _ in MODELS for i, _ in impls}
    lines = []
    for r in range(args.rounds):
        for model, _, steps in MODELS:
            order = impls if r % 2 == 0 else impls[::-1]
            for impl, binary in order:
                line = run_one(binary, model, steps, env)
                check_line(line)
                line["round"] = r + 1
                lines.append(line)
                cpu[(model, impl)].append(line["cpu_us_per_step"])
        print(f"round {r + 1}/{args.rounds} done, load {os.getloadavg()[0]:.2f}", file=sys.stderr)
    end = datetime.datetime.now(datetime.timezone.utc)
    load_end = os.getloadavg()
    if args.jsonl:
        with open(args.jsonl, "a", encoding="utf-8") as f:
            for line in lines:
                f.write(json.dumps(line) + "\n")

    print(f"Commit {commit_of_repo()}, {start:%Y-%m-%d %H:%M}-{end:%H:%M} UTC, {args.rounds} interleaved rounds; "
          f"load average (1, 5, 15 min) {load_start[0]:.2f} / {load_start[1]:.2f} / {load_start[2]:.2f} at the start, "
          f"{load_end[0]:.2f} / {load_end[1]:.2f} / {load_end[2]:.2f} at the end. CPU time per training step "
          f"(float32; LibTorch on 1 thread; GLIBC_TUNABLES and MSP_MALLOC unset), the median over the rounds, "
          f"each round's value in brackets:")
    print()
    print("| model | steps per run | msp | LibTorch 1.13 | LibTorch / msp |")
    print("|---|---:|---:|---:|---:|")
    for model, label, steps in MODELS:
        ms, ts = cpu[(model, "msp")], cpu[(model, "libtorch")]
        m, t = statistics.median(ms), statistics.median(ts)
        print(f"| {label} | {steps} | {fmt_us(m)} µs ({' / '.join(fmt_us(x) for x in ms)}) "
              f"| {fmt_us(t)} µs ({' / '.join(fmt_us(x) for x in ts)}) | {t / m:.1f}x |")


if __name__ == "__main__":
    main()

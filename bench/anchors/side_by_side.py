#!/usr/bin/env python3
"""The side-by-side table of scripts/bench-side-by-side.sh, from its JSON lines.

  side_by_side.py RUNS.jsonl [--command TEXT]

Each line is one process's JSON result (msp bench --json, pytorch_anchor.py,
libtorch_anchor) with "impl" (msp, pytorch, libtorch) and "round" added.
Prints, per (workload, mode): the median wall rate (steps/s) and the median
rate per CPU-second of each implementation over the rounds, and the ratios
msp / anchor of those medians. Every value comes from the same file, i.e.
from runs interleaved in one sitting. Standard library only (no torch).

A line's "set" (the anchors and msp bench --json print it) is the run's `--set` overrides, {key: value}; none means no
override. Runs are put side by side only when their overrides are equal:
every (workload, mode, overrides) is a row of its own, with a "set" column
when any run has overrides, and a file in which the implementations of one
(workload, mode) ran with different overrides is refused, naming them.
"""
import argparse
import json
import statistics
import sys

IMPLS = ("msp", "pytorch", "libtorch")
NAMES = {"msp": "msp", "pytorch": "PyTorch", "libtorch": "LibTorch"}


def load(path):
    rows = []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                r = json.loads(line)
            except json.JSONDecodeError as e:
                raise SystemExit(f"side_by_side: {path}:{n}: not JSON ({e.msg})")
            for key in ("impl", "workload", "mode", "steps_per_s"):
                if key not in r:
                    raise SystemExit(f"side_by_side: {path}:{n}: no \"{key}\"")
            if r["impl"] not in IMPLS:
                raise SystemExit(f"side_by_side: {path}:{n}: unknown impl \"{r['impl']}\"")
            sets = r.get("set", {})
            if not isinstance(sets, dict) or not all(
                    isinstance(v, int) and not isinstance(v, bool) for v in sets.values()):
                raise SystemExit(f"side_by_side: {path}:{n}: \"set\" is not an object of integers")
            r["set"] = set_text(sets)
            rows.append(r)
    check_sets(path, rows)
    return rows


def set_text(sets):
    """The overrides as one canonical text, keys sorted: "batch_size=64 network.features=20"."""
    return " ".join(f"{k}={sets[k]}" for k in sorted(sets))


def check_sets(path, rows):
    """Refuses a file in which the implementations of one (workload, mode)
    ran with different overrides: their ratios would compare different work."""
    seen = {}
    for r in rows:
        seen.setdefault((r["workload"], r["mode"]), {}).setdefault(r["impl"], set()).add(r["set"])
    for (wl, mode), by_impl in seen.items():
        variants = {frozenset(v) for v in by_impl.values()}
        if len(variants) > 1:
            said = "; ".join(f"{NAMES[i]} with " + ", ".join(f"{{{t}}}" for t in sorted(by_impl[i]))
                             for i in IMPLS if i in by_impl)
            raise SystemExit(f"side_by_side: {path}: {wl} {mode}: the implementations ran with different "
                             f"--set overrides ({said}); only equal overrides are put side by side")


def fmt_rate(x):
    return "—" if x is None else f"{x:,.0f}"


def fmt_ratio(a, b):
    if a is None or b is None or b <= 0:
        return "—"
    r = a / b
    return f"{r:,.0f}x" if r >= 10 else f"{r:.2f}x"


def median_of(rows, key):
    vals = [r[key] for r in rows if isinstance(r.get(key), (int, float)) and r[key] > 0]
    return statistics.median(vals) if vals else None


def table(rows):
    cells = {}
    for r in rows:
        cells.setdefault((r["workload"], r["mode"], r["set"]), {}).setdefault(r["impl"], []).append(r)
    with_sets = any(r["set"] for r in rows)
    out = ["| workload | mode | " + ("set | " if with_sets else "") +
           "msp | PyTorch | LibTorch | msp / PyTorch | msp / LibTorch "
           "| msp per CPU-s | PyTorch per CPU-s | LibTorch per CPU-s | msp / PyTorch, CPU | msp / LibTorch, CPU "
           "| rounds |",
           "|---|---|" + ("---|" if with_sets else "") + "---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for (wl, mode, sets), c in cells.items():
        wall = {i: median_of(c.get(i, []), "steps_per_s") for i in IMPLS}
        cpu = {i: median_of(c.get(i, []), "steps_per_cpu_s") for i in IMPLS}
        rounds = "/".join(str(len(c.get(i, []))) for i in IMPLS)
        set_cell = (f"{sets or '—'} | " if with_sets else "")
        out.append(f"| {wl} | {mode} | {set_cell}{fmt_rate(wall['msp'])} | {fmt_rate(wall['pytorch'])} | "
                   f"{fmt_rate(wall['libtorch'])} | {fmt_ratio(wall['msp'], wall['pytorch'])} | "
                   f"{fmt_ratio(wall['msp'], wall['libtorch'])} | {fmt_rate(cpu['msp'])} | "
                   f"{fmt_rate(cpu['pytorch'])} | {fmt_rate(cpu['libtorch'])} | "
                   f"{fmt_ratio(cpu['msp'], cpu['pytorch'])} | {fmt_ratio(cpu['msp'], cpu['libtorch'])} | {rounds} |")
    return out


def spread(rows):
    """One line per cell and implementation: every round's wall rate, in round order."""
    out = []
    cells = {}
    for r in rows:
        cells.setdefault((r["workload"], r["mode"], r["set"], r["impl"]), []).append(r)
    for (wl, mode, sets, impl), rs in cells.items():
        rs.sort(key=lambda r: r.get("round", 0))
        label = f"{wl} {mode}" + (f" [{sets}]" if sets else "")
        out.append(f"{label} {NAMES[impl]}: " + " / ".join(fmt_rate(r["steps_per_s"]) for r in rs))
    return out


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", help="JSON lines, one per process")
    ap.add_argument("--command", default="", help="the command that produced them, printed under the table")
    args = ap.parse_args(argv)
    rows = load(args.runs)
    if not rows:
        raise SystemExit(f"side_by_side: {args.runs}: no runs")
    print("\n".join(table(rows)))
    loads = [r["loadavg_1m"] for r in rows if isinstance(r.get("loadavg_1m"), (int, float)) and r["loadavg_1m"] >= 0]
    print()
    if loads:
        print(f"1-minute load average at the end of each run: {min(loads):.2f}-{max(loads):.2f} "
              f"(median {statistics.median(loads):.2f}), {len(rows)} runs")
    print("wall steps/s of each round:")
    for line in spread(rows):
        print("  " + line)
    if args.command:
        print(f"command: {args.command}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

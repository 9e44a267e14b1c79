#!/usr/bin/python3
"""Summary of a 2026-12-24-vs-2ea6a3e.sh run: medians, ranges and paired ratios.

Usage: 2026-12-24-vs-2ea6a3e-summary.py RUN.jsonl

Every cell (workload, binary) is measured once per round; the ratios the
issue asks for are also given per round (both cells of a ratio ran one after
the other in that round), their median and range, so a noisy round moves
both terms together.
"""
import json
import statistics
import sys

rows = [json.loads(l) for l in open(sys.argv[1])]
by = {}
per_round = {}
labels = []
for r in rows:
    by.setdefault((r["label"], r["bin"]), []).append(r["r"]["steps_per_s"])
    per_round[(r["round"], r["label"], r["bin"])] = r["r"]["steps_per_s"]
    if r["label"] not in labels:
        labels.append(r["label"])
rounds = sorted({r["round"] for r in rows})
med = {k: statistics.median(v) for k, v in by.items()}


def rng(v):
    return f"{min(v):,.0f}-{max(v):,.0f}"


print("| workload | 2ea6a3e steps/s (median; range) | now (median; range) | now / 2ea6a3e (medians) | per round: median (range) |")
print("|---|---:|---:|---:|---:|")
for l in labels:
    o, n = med[(l, "old")], med[(l, "new")]
    pr = [per_round[(k, l, "new")] / per_round[(k, l, "old")] for k in rounds]
    print(f"| `{l}` | {o:,.0f}; {rng(by[(l, 'old')])} | {n:,.0f}; {rng(by[(l, 'new')])} | {n / o:.2f}x "
          f"| {statistics.median(pr):.2f}x ({min(pr):.2f}-{max(pr):.2f}) |")
print()
learned = "maze-memory --set memory.grad=window"
for b, name in (("new", "now"), ("old", "2ea6a3e")):
    a = [per_round[(k, "acrobot-target", b)] / per_round[(k, "env-acrobot", b)] for k in rounds]
    c = [per_round[(k, "maze-memory", b)] / per_round[(k, learned, b)] for k in rounds]
    print(f"{name}: acrobot-target / env-acrobot {med[('acrobot-target', b)] / med[('env-acrobot', b)]:.0%} "
          f"(medians; per round {statistics.median(a):.0%}, {min(a):.0%}-{max(a):.0%}); "
          f"learned / fixed memory cost per step {med[('maze-memory', b)] / med[(learned, b)]:.3f}x "
          f"(per round {statistics.median(c):.3f}x, {min(c):.3f}-{max(c):.3f})")
loads = [r["r"].get("loadavg_1m", 0) for r in rows]
print(f"rounds: {len(rounds)}; load average (1 min) at the cells' ends: {min(loads):.2f}-{max(loads):.2f}")

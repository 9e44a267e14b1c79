import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
by = {}
for r in rows:
    by.setdefault((r["label"], r["bin"]), []).append(r["r"]["steps_per_s"])
labels = []
for r in rows:
    if r["label"] not in labels: labels.append(r["label"])
med = {k: statistics.median(v) for k, v in by.items()}
print("| workload | 2ea6a3e steps/s | now steps/s | now / 2ea6a3e |")
print("|---|---:|---:|---:|")
for l in labels:
    o, n = med[(l, "old")], med[(l, "new")]
    print(f"| `{l}` | {o:,.0f} | {n:,.0f} | {n/o:.2f}x |")
ea = med[("env-acrobot", "new")]
print()
print(f"acrobot-target / env-acrobot (now): {med[('acrobot-target','new')]/ea:.0%}; (2ea6a3e): {med[('acrobot-target','old')]/med[('env-acrobot','old')]:.0%}")
for b in ("old", "new"):
    print(f"learned / fixed memory cost per step ({b}): {med[('maze-memory', b)]/med[('maze-memory --set memory.grad=window', b)]:.3f}x")
print("rounds:", len(rows) // (2 * len(labels)), "loadavg:", sorted({round(r['r'].get('loadavg_1m', 0), 2) for r in rows})[:3], "...")

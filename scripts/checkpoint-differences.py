#!/usr/bin/env python3
"""Differences between settings at each checkpoint of an msp experiment folder.

For each setting, each seed's mean target reward over the `window` target
episodes ending at each checkpoint (from its runs/<label>/seed-<n>/log.jsonl),
then, per pair, the difference of the setting means with a percentile
bootstrap 95% interval (seeds resampled within each setting, 10,000
resamples, seed 20180611), the method of `msp report`'s comparison tables.
docs/results/paper-claims.md and paper-mazebase.md quote its output.

Usage: scripts/checkpoint-differences.py DIR WINDOW CHECKPOINTS PAIRS
  e.g. scripts/checkpoint-differences.py runs/paper-mazebase 10000 \
         100000,200000,300000,400000,500000,600000,700000 \
         selfplay-vs-no-selfplay,memory-vs-selfplay,memory-learned-vs-memory
Standard library only.
"""
import glob, os, random, sys, statistics as st
root, window = sys.argv[1], int(sys.argv[2])
cps = [int(x) for x in sys.argv[3].split(',')]
pairs = [p.split('-vs-') for p in sys.argv[4].split(',')]
vals = {}
for f in sorted(glob.glob(root + '/runs/*/seed-*/log.jsonl')):
    label = f.split('/runs/')[-1].split('/')[0]
    r = []
    with open(f) as fh:
        for line in fh:
            if line.startswith('{"kind":"target"'):
                i = line.index('"reward":') + 9
                r.append(float(line[i:line.index(',', i)]))
    vals.setdefault(label, []).append([sum(r[c - window:c]) / window for c in cps])
rng = random.Random(20180611)
for a, b in pairs:
    for j, c in enumerate(cps):
        xa = [v[j] for v in vals[a]]; xb = [v[j] for v in vals[b]]
        d = st.mean(xa) - st.mean(xb)
        bs = sorted(st.mean(rng.choices(xa, k=len(xa))) - st.mean(rng.choices(xb, k=len(xb))) for _ in range(10000))
        print(f"{a} - {b} @ {c}: {d:+.3f} [{bs[249]:+.3f}, {bs[9749]:+.3f}]  n={len(xa)}/{len(xb)}")

#!/bin/bash
# Same run, idle machine: the 2ea6a3e binary and the current one, interleaved, pinned to core 1.
# ROUNDS (default 3, as on 2026-12-24): how many times every cell is measured.
old=${OLD:-/work/wt/old-2ea6a3e-build/bin/msp}  # the 2ea6a3e binary
new=${NEW:-build/bin/msp}
out=${OUT:-bench-vs-2ea6a3e.jsonl}
rounds=${ROUNDS:-3}
: > "$out"
for round in $(seq 1 "$rounds"); do
  for wl in "env-acrobot" "acrobot-target" "env-mazebase" "maze-target" "maze-memory" "maze-memory --set memory.grad=window"; do
    for b in old new; do
      bin=$old; [ $b = new ] && bin=$new
      line=$(taskset -c 1 $bin bench --workload $wl --seconds 5 --warmup 1 --json 2>/dev/null | tail -1)
      echo "{\"round\":$round,\"bin\":\"$b\",\"label\":\"$wl\",\"r\":$line}" >> "$out"
    done
  done
done

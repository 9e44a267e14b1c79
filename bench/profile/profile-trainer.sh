#!/usr/bin/env bash
# The instruction profile of docs/performance.md ("Where the trainer's time
# goes"): each trainer workload of `msp bench` under valgrind's callgrind at
# two run lengths, then bench/profile/step_costs.py's table of instructions
# per environment step (the difference of the two runs, so start-up and the
# shared first cycles cancel). With TRAIN=1 also `msp train` at two lengths
# per workload, which adds the log and the checkpoints.
#
# Usage: bench/profile/profile-trainer.sh [OUT_DIR]   (default runs/profile)
#   MSP=path/to/msp (default build/bin/msp), TRAIN=1, WORKLOADS (default "acrobot-target maze-target
#   maze-memory maze-memory-window"; the last is maze-memory with --set memory.grad=window)
# Needs valgrind and Debian's python3. Under callgrind msp runs some 50x slower:
# the bench pairs and the train pairs take a few minutes each on a free core.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
out="${1:-$root/runs/profile}"
msp="${MSP:-$root/build/bin/msp}"
py="${PYTHON:-/usr/bin/python3}"
workloads="${WORKLOADS:-acrobot-target maze-target maze-memory maze-memory-window}"
mkdir -p "$out"

cg() {  # cg NAME ARGS...: one callgrind run of msp, output NAME.out, stdout NAME.json
  local name="$1"
  shift
  valgrind --tool=callgrind --callgrind-out-file="$out/$name.out" "$msp" "$@" >"$out/$name.json" 2>"$out/$name.log"
}

for w in $workloads; do
  set_args=()
  wl="$w"
  if [ "$w" = maze-memory-window ]; then
    wl=maze-memory
    set_args=(--set memory.grad=window)
  fi
  # --seconds 0: the warm-up cycle and one measured cycle; the long run
  # repeats them (same seed) and runs more whole cycles.
  case "$wl" in
    acrobot-target) long=3 ;;
    maze-target) long=20 ;;
    *) long=30 ;;
  esac
  cg "$w.short" bench --workload "$wl" "${set_args[@]}" --seconds 0 --warmup 0 --json
  cg "$w.long" bench --workload "$wl" "${set_args[@]}" --seconds "$long" --warmup 0 --json
  echo "## msp bench --workload $wl ${set_args[*]}"
  "$py" "$root/bench/profile/step_costs.py" "$out/$w.short.out" "$out/$w.long.out" "$out/$w.short.json" "$out/$w.long.json"
  echo
done

if [ "${TRAIN:-0}" = 1 ]; then
  # The same configurations through `msp train` (the log, the default
  # checkpoint every 50 Bob updates); lengths chosen so that the difference
  # holds whole checkpoint periods: Acrobot 100 episodes (2 checkpoints),
  # maze-target 50 batches (1), maze-memory 10 schedule periods (1).
  train_pair() {  # train_pair NAME SHORT LONG ARGS...
    local name="$1" short="$2" long="$3"
    shift 3
    for n in "$short" "$long"; do
      rm -rf "$out/train-$name-$n"
      valgrind --tool=callgrind --callgrind-out-file="$out/train-$name-$n.out" "$msp" train --quiet \
        --out "$out/train-$name-$n" --set target_episodes="$n" "$@" >"$out/train-$name-$n.log" 2>&1
    done
    echo "## msp train $* (target_episodes $short and $long)"
    "$py" "$root/bench/profile/step_costs.py" "$out/train-$name-$short.out" "$out/train-$name-$long.out" \
      "$out/train-$name-$short/summary.json" "$out/train-$name-$long/summary.json"
    echo
  }
  train_pair acrobot-target 2 102 --set env=acrobot --set setting=no-selfplay
  train_pair maze-target 512 13312 --set env=mazebase-lightkey --set setting=no-selfplay
  train_pair maze-memory 1024 11264 --set env=mazebase-lightkey
fi

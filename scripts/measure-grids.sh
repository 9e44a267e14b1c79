#!/usr/bin/env bash
# The disk a whole grid takes, before and after compressed logs and
# checkpoints, extrapolated from measured runs (docs/performance.md,
# "Compressed logs"): the paper grids and the control grids hold hundreds of
# runs and no longer fit on the development machine's disk as they were.
#
# Usage: scripts/measure-grids.sh [OUT (default runs/measure-grids)] [DIVISOR (default 10)] [JOBS (default 2)]
# Env:   MSP_BUILD  a build folder with bin/msp (default build/)
#
# For each grid file, every label is run once (seed 1) at 1/DIVISOR of its
# target episodes, with default options (compressed logs, every line kept).
# Per label it measures: the compressed log, its text (`msp log cat`), the
# exploration file (compressed and text), and the checkpoints kept
# (compressed, and decompressed with the zstd tool). Then per run of the
# full grid:
#   after  = DIVISOR x compressed log + exploration + kept checkpoints + small files
#   before = DIVISOR x log text + exploration text + the checkpoints decompressed
# (before is what the plain format writes with today's checkpoint contents
# and the default of two kept: the format of 2026-12-17 kept every session's
# checkpoints and stored Alice's network and memory in no-self-play runs too,
# so it was larger still). The log grows with the episodes; the exploration
# file is a reservoir (at most log.reservoir_size pairs) and the checkpoints
# are of fixed size, so neither is scaled. Grid = the sum over its labels of
# seeds x per run. Prints one line per label and one per grid; measured
# bytes only, the extrapolation shown as such.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(realpath -m "${1:-$root/runs/measure-grids}")"
div="${2:-10}"
jobs="${3:-2}"
msp="${MSP_BUILD:-$root/build}/bin/msp"
[ -x "$msp" ] || { echo "measure-grids: $msp is missing (build first)" >&2; exit 2; }
command -v zstd >/dev/null || { echo "measure-grids: the zstd tool is missing (bash scripts/install-deps.sh)" >&2; exit 2; }
mkdir -p "$out"
grids=(paper-mazebase paper-acrobot control-lightkey control-lightkey-small control-mountaincar
       control-mountaincar-memory)

text_bytes() { "$msp" log cat "$1" | wc -c; }

printf '%-28s %-30s %5s %12s %12s %12s %12s %12s %12s\n' grid label seeds log_zst log_text expl_zst expl_text \
  ckpt_zst ckpt_raw
total_before=0
total_after=0
for g in "${grids[@]}"; do
  src="$root/configs/$g.toml"
  target=$(sed -n 's/^target_episodes = \([0-9]*\)$/\1/p' "$src" | head -1)
  seeds=$(sed -n 's/^seeds = \[\(.*\)\]$/\1/p' "$src" | head -1 | tr ',' '\n' | grep -c '[0-9]')
  small=$((target / div))
  f="$out/$g.toml"
  # one seed, 1/DIVISOR of the budget; the report's checkpoints dropped (no report is made)
  sed -e "s/^target_episodes = .*/target_episodes = $small/" -e 's/^seeds = .*/seeds = [1]/' \
      -e '/^checkpoints = /d' "$src" >"$f"
  "$msp" experiment -q "$f" --out "$out/$g" -j "$jobs"
  grid_before=0
  grid_after=0
  for run in "$out/$g"/runs/*/seed-1; do
    label="$(basename "$(dirname "$run")")"
    log_zst=$(stat -c %s "$run/log.jsonl.zst")
    log_text=$(text_bytes "$run/log.jsonl.zst")
    expl_zst=0
    expl_text=0
    if [ -e "$run/exploration.jsonl.zst" ]; then
      expl_zst=$(stat -c %s "$run/exploration.jsonl.zst")
      expl_text=$(text_bytes "$run/exploration.jsonl.zst")
    fi
    ckpt_zst=0
    ckpt_raw=0
    for c in "$run"/checkpoints/*.zst; do
      [ -e "$c" ] || continue
      ckpt_zst=$((ckpt_zst + $(stat -c %s "$c")))
      ckpt_raw=$((ckpt_raw + $(zstd -q -dc "$c" | wc -c)))
    done
    other=$(( $(du -sb "$run" | cut -f1) - log_zst - expl_zst - ckpt_zst ))
    after=$((div * log_zst + expl_zst + ckpt_zst + other))
    before=$((div * log_text + expl_text + ckpt_raw + other))
    grid_before=$((grid_before + seeds * before))
    grid_after=$((grid_after + seeds * after))
    printf '%-28s %-30s %5d %12d %12d %12d %12d %12d %12d\n' "$g" "$label" "$seeds" "$log_zst" "$log_text" "$expl_zst" \
      "$expl_text" "$ckpt_zst" "$ckpt_raw"
    printf '%-28s %-30s per run of %d target episodes, extrapolated: before %d, after %d bytes\n' "$g" "$label" \
      "$target" "$before" "$after"
    # what each kind of line costs: lines, bytes, mean bytes per line (the text)
    "$msp" log cat "$run" | awk -v g="$g" -v l="$label" '
      { k = $0; sub(/^\{"kind":"/, "", k); sub(/".*/, "", k); n[k]++; b[k] += length($0) + 1 }
      END { for (k in n) printf "%-28s %-30s   %-9s %9d lines %12d bytes %7.1f bytes/line\n", g, l, k, n[k], b[k], b[k] / n[k] }' | sort
  done
  printf '%-28s grid: before %d bytes, after %d bytes (ratio %s)\n' "$g" "$grid_before" "$grid_after" \
    "$(awk -v a="$grid_after" -v b="$grid_before" 'BEGIN{printf "%.3f", a / b}')"
  total_before=$((total_before + grid_before))
  total_after=$((total_after + grid_after))
done
printf 'all grids: before %d bytes, after %d bytes\n' "$total_before" "$total_after"

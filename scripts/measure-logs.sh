#!/usr/bin/env bash
# What a run folder costs on disk, and what compressing its log costs in CPU
# (docs/performance.md, "Compressed logs"; issue: logs that fit on a disk).
#
# Usage: scripts/measure-logs.sh [OUT (default runs/measure-logs)] [JOBS (default 2)]
# Env:   MSP_BUILD  a build folder with bin/msp (default build/)
#
# Runs, with default options except the log format, each twice (log.format =
# "jsonl.zst", the default, and "jsonl"), seed 1:
#   paper-mazebase   configs/paper-mazebase.toml's no-selfplay and memory
#                    settings, 700K target episodes
#   lightkey-6x6     configs/control-lightkey-small.toml's
#                    selfplay-repeat-small, 300K target episodes
# then prints: per grid, its CPU seconds (user + system, /usr/bin/time); per
# run, the bytes of the folder, its log, exploration file and checkpoints and
# its wall seconds (timing.jsonl); the CPU of `msp log compress` on a copy of
# each plain grid (compression and the verifying decompression: an upper
# bound of what writing the compressed format adds); and `msp report` on each
# experiment folder three times per format, alternating (CPU seconds).
# Everything it prints is measured; nothing is typed in. About 25 CPU-minutes.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(realpath -m "${1:-$root/runs/measure-logs}")"
jobs="${2:-2}"
msp="${MSP_BUILD:-$root/build}/bin/msp"
[ -x "$msp" ] || { echo "measure-logs: $msp is missing (build first)" >&2; exit 2; }
command -v /usr/bin/time >/dev/null || { echo "measure-logs: /usr/bin/time is missing (apt-get install time)" >&2; exit 2; }
mkdir -p "$out"

# make_file SRC NAME FORMAT: SRC with one seed, its experiment renamed, the log format set.
make_file() {
  local src="$1" name="$2" format="$3" dst="$out/$2-$3.toml"
  { echo "[log]"; echo "format = \"$format\""; } >"$dst.head"
  sed -e "s/^seeds = .*/seeds = [1]/" -e "s/^name = \".*\"/name = \"$name-$format\"/" "$root/$src" >"$dst.body"
  # TOML: top-level keys come before the first table; [log] goes just there.
  awk -v head="$dst.head" 'BEGIN{done=0} /^\[/ && !done { while ((getline l < head) > 0) print l; done=1 } {print}' \
    "$dst.body" >"$dst"
  rm -f "$dst.head" "$dst.body"
  grep -q "^seeds = \[1\]$" "$dst"
  echo "$dst"
}

# cpu_of CMD...: runs CMD, prints its user + system CPU seconds.
cpu_of() {
  local t e rc=0
  t="$(mktemp "$out/.time.XXXXXX")"
  e="$(mktemp "$out/.stderr.XXXXXX")"
  /usr/bin/time -o "$t" -f '%U %S' "$@" >/dev/null 2>"$e" || rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "measure-logs: '$*' exited $rc:" >&2
    cat "$e" >&2
    exit 1
  fi
  awk '{printf "%.2f", $1 + $2}' "$t"
  rm -f "$t" "$e"
}

cases=("paper-mazebase configs/paper-mazebase.toml no-selfplay memory"
       "lightkey-6x6 configs/control-lightkey-small.toml selfplay-repeat-small")
echo "== runs, CPU seconds (user+sys), the two formats of a label side by side =="
for c in "${cases[@]}"; do
  read -r name src labels <<<"$c"
  for format in jsonl.zst jsonl; do make_file "$src" "$name" "$format" >/dev/null; done
  for l in $labels; do
    for format in jsonl.zst jsonl; do
      ( echo "$name $l $format: cpu $(cpu_of "$msp" experiment -q "$out/$name-$format.toml" --out "$out/$name-$format" \
          -j 1 --only "$l") s" ) &
    done
    wait
  done
  rm -rf "$out/$name-compressed"
  cp -r "$out/$name-jsonl" "$out/$name-compressed"
  echo "$name: msp log compress of the plain folders (compression + verifying decompression): cpu $(cpu_of "$msp" log compress -q "$out/$name-compressed") s"
done

echo "== checkpoint compression: per checkpoint (level of nn::Checkpoint, median of 5, python3-zstandard) x checkpoints written =="
for dir in "$out"/*-jsonl.zst/runs/*/seed-*; do
  [ -e "$dir/summary.json" ] || continue
  n=$(grep -c '"kind":"checkpoint"' "$dir/timing.jsonl")
  /usr/bin/python3 - "$dir" "$n" <<'PY'
import glob, statistics, sys, time
import zstandard
d, n = sys.argv[1], int(sys.argv[2])
f = sorted(glob.glob(d + "/checkpoints/*.safetensors.zst"))[-1]
raw = zstandard.ZstdDecompressor().decompress(open(f, "rb").read())
c = zstandard.ZstdCompressor(level=1, write_checksum=True, write_content_size=True)
ts = []
for _ in range(5):
    t = time.process_time(); c.compress(raw); ts.append(time.process_time() - t)
m = statistics.median(ts)
head, tail = d.rsplit("/runs/", 1)
print(f"{head.split('/')[-1]}/{tail}: {len(raw)} bytes raw, {m * 1e3:.1f} ms each x {n} = {m * n:.2f} s")
PY
done

echo "== log compression alone: the plain log cut into msp's frames (whole lines, 32 KiB), each compressed at msp's level (python3-zstandard, median of 3) =="
for dir in "$out"/*-jsonl/runs/*/seed-*; do
  [ -e "$dir/summary.json" ] || continue
  /usr/bin/python3 - "$dir" <<'PY'
import statistics, sys, time
import zstandard
d = sys.argv[1]
text = open(d + "/log.jsonl", "rb").read()
frames, b, k = [], 0, 32 * 1024
while b < len(text):
    e = min(len(text), b + k)
    if e < len(text):
        nl = text.find(b"\n", e - 1)
        e = len(text) if nl < 0 else nl + 1
    frames.append(text[b:e])
    b = e
c = zstandard.ZstdCompressor(level=6, write_checksum=True, write_content_size=True)
ts, n = [], 0
for _ in range(3):
    t = time.process_time()
    n = sum(len(c.compress(f)) for f in frames)
    ts.append(time.process_time() - t)
head, tail = d.rsplit("/runs/", 1)
name = head.split("/")[-1] + "/" + tail
print(f"{name}: {len(text)} bytes of text in {len(frames)} frames -> {n} bytes, {statistics.median(ts):.2f} s")
PY
done

echo "== run folders (bytes) =="
printf '%-44s %12s %12s %12s %12s %10s\n' run folder log exploration checkpoints wall_s
for dir in "$out"/*/runs/*/seed-*; do
  [ -e "$dir/summary.json" ] || continue  # the other labels of the grid files: laid out, never run
  folder=$(du -sb "$dir" | cut -f1)
  log=$(stat -c %s "$dir"/log.jsonl* 2>/dev/null | head -1)
  expl=$(stat -c %s "$dir"/exploration.jsonl* 2>/dev/null | head -1 || echo 0)
  ck=$(du -sb "$dir/checkpoints" 2>/dev/null | cut -f1 || echo 0)
  # its wall time, as the run recorded it
  cpu=$(tail -1 "$dir/timing.jsonl" | sed -n 's/.*"elapsed_s":\([0-9.e+-]*\).*/\1/p')
  printf '%-44s %12s %12s %12s %12s %10s\n' "${dir#"$out"/}" "$folder" "$log" "${expl:-0}" "$ck" "${cpu:--}"
done

echo "== msp report, CPU seconds (user+sys), 3 rounds alternating =="
for c in "${cases[@]}"; do
  read -r name _ _ <<<"$c"
  for round in 1 2 3; do
    for format in jsonl.zst jsonl; do
      echo "$name $format round $round: cpu $(cpu_of "$msp" report -q --no-figures "$out/$name-$format") s"
    done
  done
done

#!/usr/bin/env bash
# Measures msp against its own PyTorch and LibTorch speed anchors
# (bench/anchors, docs/performance.md "The anchors"), interleaved in one
# sitting, and prints the median table that docs/performance.md quotes. The
# machine may be shared and noisy: only ratios of runs made side by side mean
# anything, so every round runs msp and both anchors on one workload before
# going on to the next, and the table gives the rate per CPU-second beside
# the wall rate.
#
# Usage: scripts/bench-side-by-side.sh [OUT.jsonl] [ROUNDS] [SECONDS]
#   OUT.jsonl  raw JSON lines, one per process (default: runs/bench-side-by-side.jsonl)
#   ROUNDS     rounds; each round runs every (workload, mode) once per implementation (default 3)
#   SECONDS    minimum measured seconds per process (default 10); every process measures
#              whole cycles after at least one warm-up cycle, so a maze anchor process takes
#              at least two cycles whatever SECONDS is (docs/performance.md gives their sizes)
# Environment:
#   WORKLOADS  space-separated workload:mode cells (default: all six, acrobot-target,
#              maze-target, maze-memory x train, infer)
#   WARMUP     warm-up seconds, msp and anchors alike (default 1)
#   SET        space-separated KEY=VALUE overrides, passed as `--set KEY=VALUE` to msp bench and
#              both anchors alike (default none), e.g. SET="batch_size=64 network.features=20";
#              the keys the anchors model: batch_size, network.features, target_max_steps, and for
#              maze-memory selfplay.t_max, schedule.target_ratio (a key a cell's workload does not
#              have stops the script before anything runs). Every JSON line records them as "set"
#              (the anchors print it; this script adds it to msp's line), and side_by_side.py puts
#              only runs with equal overrides side by side.
#   MSP        the msp binary (default: build/bin/msp, brought up to date here with CMake)
#   ANCHOR_BUILD  build folder of the LibTorch anchor (default: build-anchors/ in the clone)
#   ANCHOR_BLAS   openblas (default when libopenblas0-openmp is installed) or netlib
#   PYTHON     the Python that has Debian's torch (default /usr/bin/python3)
#
# Needs the anchors' packages, which are not msp's dependencies:
#   bash scripts/install-anchor-deps.sh
# The anchors run with their BLAS named through LD_LIBRARY_PATH and glibc's
# mmap/trim thresholds raised (GLIBC_TUNABLES: the dense maze backward frees
# and re-allocates a 3 MB gradient every step, and glibc's defaults page-fault
# it in every time; msp sets the same thresholds itself at start-up,
# bin/main.cpp Note [malloc tuning]). msp runs as users run it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/runs/bench-side-by-side.jsonl}"
rounds="${2:-3}"
seconds="${3:-10}"
warmup="${WARMUP:-1}"
cells="${WORKLOADS:-acrobot-target:train acrobot-target:infer maze-target:train maze-target:infer maze-memory:train maze-memory:infer}"
msp="${MSP:-$root/build/bin/msp}"
anchor_build="${ANCHOR_BUILD:-$root/build-anchors}"
py="${PYTHON:-/usr/bin/python3}"  # Debian's python3, where python3-torch lives
openblas_dir=/usr/lib/x86_64-linux-gnu/openblas-openmp
netlib_dirs=/usr/lib/x86_64-linux-gnu/blas:/usr/lib/x86_64-linux-gnu/lapack

die() { echo "bench-side-by-side: $*" >&2; exit 2; }
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || die "ROUNDS must be a positive integer, got '$rounds'"
[[ "$seconds" =~ ^[0-9]+([.][0-9]+)?$ ]] || die "SECONDS must be a number, got '$seconds'"
for c in $cells; do
  case "$c" in
    acrobot-target:train|acrobot-target:infer|maze-target:train|maze-target:infer|maze-memory:train|maze-memory:infer) ;;
    *) die "unknown cell '$c' in WORKLOADS (workload:mode, e.g. maze-target:train)" ;;
  esac
done
read -r -a set_pairs <<<"${SET:-}"
set_args=()
for p in "${set_pairs[@]}"; do set_args+=(--set "$p"); done
# Each workload's overrides as the anchors resolve them (--describe needs no
# torch, and exits 2 naming a bad pair), to check them before anything runs
# and to record them in msp's line as the anchors record them in theirs.
declare -A set_json
for c in $cells; do
  wl="${c%%:*}"
  [ -n "${set_json[$wl]:-}" ] && continue
  described="$("$py" "$root/bench/anchors/pytorch_anchor.py" --workload "$wl" "${set_args[@]}" --describe)" ||
    die "SET='${SET:-}' does not apply to $wl (the line above says why)"
  set_json[$wl]="$(printf '%s' "$described" |
    "$py" -c 'import json, sys; print(json.dumps(json.load(sys.stdin)["set"], separators=(",", ":")))')"
done

"$py" -c "import torch, numpy" 2>/dev/null ||
  die "$py cannot import torch and numpy: run bash scripts/install-anchor-deps.sh"
case "${ANCHOR_BLAS:-}" in
  "") if [ -d "$openblas_dir" ]; then blas=openblas; else blas=netlib; fi ;;
  openblas|netlib) blas="$ANCHOR_BLAS" ;;
  *) die "ANCHOR_BLAS must be openblas or netlib, got '$ANCHOR_BLAS'" ;;
esac
if [ "$blas" = openblas ]; then
  [ -d "$openblas_dir" ] || die "$openblas_dir missing: run bash scripts/install-anchor-deps.sh"
  anchor_lib_path="$openblas_dir"
else
  anchor_lib_path="$netlib_dirs"
fi

# msp: the given binary, or build/bin/msp brought up to date with the tree
# (Release, configured here if build/ is not; only the binary, not the tests).
if [ -n "${MSP:-}" ]; then
  [ -x "$msp" ] || die "$msp is not an executable"
else
  echo "bench-side-by-side: building msp in $root/build" >&2
  if [ ! -f "$root/build/CMakeCache.txt" ]; then
    cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  cmake --build "$root/build" -j "$(nproc 2>/dev/null || echo 2)" --target msp >/dev/null
fi
# The LibTorch anchor: its own CMake project (bench/anchors/CMakeLists.txt),
# rebuilt only when its source changed.
echo "bench-side-by-side: building the LibTorch anchor into $anchor_build" >&2
cmake -S "$root/bench/anchors" -B "$anchor_build" -DCMAKE_BUILD_TYPE=Release >/dev/null ||
  die "CMake cannot configure bench/anchors (LibTorch missing? run bash scripts/install-anchor-deps.sh)"
cmake --build "$anchor_build" -j "$(nproc 2>/dev/null || echo 2)" >/dev/null
ref="$anchor_build/libtorch_anchor"

mkdir -p "$(dirname "$out")"
: > "$out"

anchor_env=(env -u OMP_NUM_THREADS -u OPENBLAS_NUM_THREADS
            LD_LIBRARY_PATH="$anchor_lib_path"
            GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=68719476736)

tag() {  # puts "round" (and for msp, whose line has none, "impl") first in a JSON line; msp's own "set" must be $3
  if [ "$1" = msp ]; then
    local line
    line="$(cat)"
    printf '%s' "$line" | "$py" -c 'import json, sys; sys.exit(json.load(sys.stdin).get("set") != json.loads(sys.argv[1]))' "$3" ||
      die "msp bench recorded other overrides than the anchors resolve ($3): $line"
    printf '%s\n' "$line" | sed -e "s/^{/{\"impl\":\"msp\",\"round\":$2,/"
  else
    sed -e "s/^{/{\"round\":$2,/"
  fi
}
last_json() {  # the last line of a process's output, which must be a JSON object
  local line
  line="$(tail -n 1)"
  [[ "$line" == "{"* ]] || die "$1 printed no JSON line"
  printf '%s\n' "$line"
}

commit="$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
start_utc="$(date -u +%Y-%m-%dT%H:%M:%SZ)"
echo "bench-side-by-side: $rounds round(s), $seconds s measured, $warmup s warm-up, anchors' BLAS $blas," \
     "overrides '${SET:-}', commit $commit, start $start_utc, load $(cut -d' ' -f1-3 /proc/loadavg)" >&2
for ((r = 1; r <= rounds; r++)); do
  for c in $cells; do
    wl="${c%%:*}" mode="${c##*:}"
    echo "round $r/$rounds: $wl $mode" >&2
    "$msp" bench --workload "$wl" --mode "$mode" "${set_args[@]}" --seconds "$seconds" --warmup "$warmup" --json |
      last_json "msp bench" | tag msp "$r" "${set_json[$wl]}" >>"$out"
    "${anchor_env[@]}" "$py" "$root/bench/anchors/pytorch_anchor.py" --workload "$wl" --mode "$mode" "${set_args[@]}" \
      --threads 1 --seconds "$seconds" --warmup "$warmup" | last_json pytorch_anchor.py | tag pytorch "$r" >>"$out"
    "${anchor_env[@]}" "$ref" --workload "$wl" --mode "$mode" "${set_args[@]}" \
      --threads 1 --seconds "$seconds" --warmup "$warmup" | last_json libtorch_anchor | tag libtorch "$r" >>"$out"
  done
done

echo "bench-side-by-side: done $(date -u +%Y-%m-%dT%H:%M:%SZ), raw runs in $out" >&2
cmd="WORKLOADS='$cells' WARMUP=$warmup SET='${SET:-}' ANCHOR_BLAS=$blas bash scripts/bench-side-by-side.sh OUT $rounds $seconds"
"$py" "$root/bench/anchors/side_by_side.py" "$out" --command "$cmd (commit $commit, $start_utc)"

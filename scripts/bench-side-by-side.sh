#!/usr/bin/env bash
# Measures msp against the PyTorch and LibTorch anchors of
# ../shared/bench-anchors, interleaved in one session (the machine is shared
# and noisy: only ratios measured side by side mean anything), and prints the
# median table that docs/performance.md quotes.
#
# Usage: scripts/bench-side-by-side.sh [OUT.jsonl] [REPS] [SECONDS]
#   OUT.jsonl  raw JSON lines, one per process (default: runs/bench-side-by-side.jsonl)
#   REPS       rounds; each round runs every pair once (default 3)
#   SECONDS    minimum measured seconds per process (default 10; the anchors'
#              maze runs always measure at least one whole update of ~17-30 s)
#
# Needs (not project dependencies, only for this comparison):
#   apt-get install -y python3-torch python3-numpy libtorch-dev libopenblas0-openmp
#   and the LibTorch anchor built: (cd ../shared/bench-anchors && ./build.sh DIR);
#   set LIBTORCH_REF=DIR/libtorch_ref (default: $TMPDIR/msp-anchors/libtorch_ref,
#   built on first use).
# The anchors run with OpenBLAS (LD_LIBRARY_PATH, as their RESULTS.md) and the
# tuned malloc setting their README gives; msp runs as users run it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
anchors="$root/../shared/bench-anchors"
out="${1:-$root/runs/bench-side-by-side.jsonl}"
reps="${2:-3}"
seconds="${3:-10}"
msp="${MSP:-$root/build/bin/msp}"
ref="${LIBTORCH_REF:-${TMPDIR:-/tmp}/msp-anchors/libtorch_ref}"
py="${PYTHON:-/usr/bin/python3}"  # Debian's python3, where python3-torch lives

[ -x "$msp" ] || { echo "bench-side-by-side: $msp not built (bash scripts/build.sh)" >&2; exit 2; }
[ -f "$anchors/pytorch_ref.py" ] || { echo "bench-side-by-side: $anchors not found" >&2; exit 2; }
"$py" -c "import torch" 2>/dev/null || { echo "bench-side-by-side: $py cannot import torch (apt-get install python3-torch)" >&2; exit 2; }
if [ ! -x "$ref" ]; then
  (cd "$anchors" && ./build.sh "$(dirname "$ref")") >/dev/null
fi
mkdir -p "$(dirname "$out")"
: > "$out"

anchor_env=(env -u OMP_NUM_THREADS -u OPENBLAS_NUM_THREADS
            LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-openmp
            GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=68719476736)

# msp workload, mode, anchor workload, anchor features
pairs=(
  "acrobot-target train acrobot 10"
  "acrobot-target infer acrobot 10"
  "maze-target train maze 50"
  "maze-memory train maze-memory 50"
)

tag() {  # adds "impl" and "round" to a JSON line
  sed -e "s/^{/{\"impl\":\"$1\",\"round\":$2,/"
}

for ((r = 1; r <= reps; r++)); do
  for p in "${pairs[@]}"; do
    read -r wl mode aw af <<<"$p"
    echo "round $r/$reps: $wl $mode" >&2
    "$msp" bench --workload "$wl" --mode "$mode" --seconds "$seconds" --json | tail -n 1 | tag msp "$r" >>"$out"
    "${anchor_env[@]}" "$py" "$anchors/pytorch_ref.py" --workload "$aw" --features "$af" --mode "$mode" \
      --threads 1 --seconds "$seconds" --warmup 2 | tail -n 1 | tag pytorch "$r" >>"$out"
    "${anchor_env[@]}" "$ref" --workload "$aw" --features "$af" --mode "$mode" \
      --threads 1 --seconds "$seconds" --warmup 2 | tail -n 1 | tag libtorch "$r" >>"$out"
  done
done

"$py" - "$out" <<'EOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
alias = {"acrobot": "acrobot-target", "maze": "maze-target", "maze-memory": "maze-memory"}
cells = {}
for r in rows:
    wl = r["workload"] if r["impl"] == "msp" else alias[r["workload"]]
    cells.setdefault((wl, r["mode"]), {}).setdefault(r["impl"], []).append(r["steps_per_s"])
print("| workload | mode | msp | PyTorch | LibTorch | msp / PyTorch | msp / LibTorch | runs |")
print("|---|---|---:|---:|---:|---:|---:|---:|")
for (wl, mode), c in cells.items():
    m = {k: statistics.median(v) for k, v in c.items()}
    print(f"| {wl} | {mode} | {m['msp']:,.0f} | {m['pytorch']:,.0f} | {m['libtorch']:,.0f} | "
          f"{m['msp'] / m['pytorch']:,.0f}x | {m['msp'] / m['libtorch']:,.0f}x | {len(c['msp'])} |")
EOF

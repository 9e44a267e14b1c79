#!/usr/bin/env bash
# A cheap check of the speed anchors' plumbing that needs no torch (the
# anchors themselves are not run: their dependencies are heavy and their
# figures are wall-clock; see docs/performance.md, "The anchors"):
#   1. pytorch_anchor.py parses every workload and mode (--describe stops
#      before importing torch) and rejects bad arguments with exit code 2;
#   2. side_by_side.py turns a fixed set of JSON lines into exactly the
#      committed table (bench/anchors/testdata), and rejects a malformed line.
# Needs only Debian's python3 (standard library).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
py="${PYTHON:-/usr/bin/python3}"
anchors="$root/bench/anchors"
fail() { echo "check-anchors: FAIL: $*" >&2; exit 1; }
checks=0

for wl in acrobot-target maze-target maze-memory; do
  for mode in train infer; do
    got="$("$py" "$anchors/pytorch_anchor.py" --workload "$wl" --mode "$mode" --seconds 3 --warmup 0.5 --seed 7 --describe)"
    for want in "\"workload\": \"$wl\"" "\"mode\": \"$mode\"" '"seconds": 3.0' '"warmup_s": 0.5' '"seed": 7'; do
      [[ "$got" == *"$want"* ]] || fail "--describe of $wl $mode lacks $want: $got"
    done
    checks=$((checks + 1))
  done
done
[[ "$("$py" "$anchors/pytorch_anchor.py" -w maze-memory --describe)" == *'"selfplay": true, "t_max": 80, "target_ratio": 4'* ]] ||
  fail "maze-memory is not the self-play loop"
checks=$((checks + 1))

for bad in "--workload maze" "--mode infer" "--workload maze-target --mode eval" \
           "--workload maze-target --seconds -1" "--workload maze-target --threads x"; do
  set +e
  # shellcheck disable=SC2086
  "$py" "$anchors/pytorch_anchor.py" $bad --describe >/dev/null 2>&1
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "pytorch_anchor.py $bad exited $rc, not 2"
  checks=$((checks + 1))
done

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$py" "$anchors/side_by_side.py" "$anchors/testdata/runs.jsonl" --command "test fixture" >"$tmp/table.md"
diff -u "$anchors/testdata/table.md" "$tmp/table.md" >&2 || fail "side_by_side.py table differs from bench/anchors/testdata/table.md"
checks=$((checks + 1))
printf '{"impl":"msp","workload":"maze-target","mode":"train"}\n' >"$tmp/bad.jsonl"
if "$py" "$anchors/side_by_side.py" "$tmp/bad.jsonl" >/dev/null 2>&1; then fail "side_by_side.py accepted a line without steps_per_s"; fi
checks=$((checks + 1))

echo "check-anchors: $checks passed, 0 failed"

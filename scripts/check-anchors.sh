#!/usr/bin/env bash
# A cheap check of the speed anchors' plumbing that needs no torch (the
# anchors themselves are not run: their dependencies are heavy and their
# figures are wall-clock; see docs/performance.md, "The anchors"):
#   1. pytorch_anchor.py parses every workload and mode (--describe stops
#      before importing torch) and rejects bad arguments with exit code 2;
#   2. pytorch_anchor.py's --set: --describe shows each override resolved and
#      recorded, and every bad pair exits 2 with one line naming its key (the
#      C++ anchor's parser is the same table, checked when it is built and run:
#      docs/performance.md, "The anchors"); bench-side-by-side.sh stops on a
#      bad SET before building or running anything;
#   3. side_by_side.py turns a fixed set of JSON lines into exactly the
#      committed table (bench/anchors/testdata), rejects a malformed line, and
#      puts only runs with equal overrides side by side.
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

# --set: each key resolved into the workload and recorded in "set".
describe_with() {  # WORKLOAD PAIR...: the --describe line with those --set pairs
  local wl="$1" args=()
  shift
  for p in "$@"; do args+=(--set "$p"); done
  "$py" "$anchors/pytorch_anchor.py" --workload "$wl" "${args[@]}" --describe
}
[[ "$(describe_with maze-target)" == *'"set": {}'* ]] || fail "--describe without --set lacks an empty \"set\""
checks=$((checks + 1))
for case in "acrobot-target batch_size=3 batch 3" "acrobot-target network.features=7 features 7" \
            "acrobot-target target_max_steps=200 target_cap 200" "maze-target batch_size=64 batch 64" \
            "maze-target network.features=20 features 20" "maze-target target_max_steps=30 target_cap 30" \
            "maze-memory batch_size=32 batch 32" "maze-memory network.features=100000 features 100000" \
            "maze-memory target_max_steps=9 target_cap 9" "maze-memory selfplay.t_max=40 t_max 40" \
            "maze-memory schedule.target_ratio=2 target_ratio 2"; do
  read -r wl pair field value <<<"$case"
  got="$(describe_with "$wl" "$pair")"
  key="${pair%%=*}"
  [[ "$got" == *"\"$field\": $value,"* ]] || fail "--set $pair on $wl does not make $field $value: $got"
  [[ "$got" == *"\"set\": {\"$key\": $value}"* ]] || fail "--set $pair on $wl is not recorded in \"set\": $got"
  checks=$((checks + 1))
done
# Applied in order after the workload's values, the last of a key winning; keys sorted in "set".
got="$(describe_with maze-memory selfplay.t_max=40 batch_size=8 'batch_size="16"' selfplay.t_max=20)"
for want in '"features": 50,' '"batch": 16,' '"t_max": 20,' '"target_ratio": 4,' \
            '"set": {"batch_size": 16, "selfplay.t_max": 20}}'; do
  [[ "$got" == *"$want"* ]] || fail "repeated --set: lacks $want: $got"
done
checks=$((checks + 1))

# --set: every bad pair exits 2 with one line naming its key.
for bad in "maze-target memory.grad=window memory.grad" "maze-memory env=acrobot env" \
           "maze-target seed=3 seed" "maze-target batch_size batch_size" "maze-target =64 =64" \
           "maze-target batch_size= batch_size" "maze-target batch_size=x batch_size" \
           "maze-target batch_size=1.5 batch_size" "maze-target batch_size=+4 batch_size" \
           "maze-target batch_size=0 batch_size" "maze-target network.features=-5 network.features" \
           "maze-target network.features=100001 network.features" \
           "maze-memory selfplay.t_max=2147483648 selfplay.t_max" \
           "maze-memory schedule.target_ratio=0 schedule.target_ratio" \
           "acrobot-target selfplay.t_max=40 selfplay.t_max" \
           "maze-target schedule.target_ratio=2 schedule.target_ratio"; do
  read -r wl pair key <<<"$bad"
  set +e
  describe_with "$wl" batch_size=8 "$pair" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "pytorch_anchor.py --workload $wl --set $pair exited $rc, not 2"
  [ ! -s "$tmp/out" ] || fail "pytorch_anchor.py --workload $wl --set $pair printed $(cat "$tmp/out")"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "--set $pair on $wl: not one line of error: $(cat "$tmp/err")"
  if ! grep -qF -- "--set " "$tmp/err" || ! grep -qF -- "$key" "$tmp/err"; then
    fail "--set $pair on $wl: the error does not name $key: $(cat "$tmp/err")"
  fi
  checks=$((checks + 1))
done
# bench-side-by-side.sh checks SET against every cell's workload before building or running.
set +e
WORKLOADS="maze-target:train acrobot-target:infer" SET="batch_size=4 selfplay.t_max=9" MSP=/nonexistent \
  bash "$root/scripts/bench-side-by-side.sh" "$tmp/sbs.jsonl" 1 1 >/dev/null 2>"$tmp/err"
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "bench-side-by-side.sh with SET=selfplay.t_max on maze-target exited $rc, not 2"
grep -qF "selfplay.t_max does not apply to maze-target" "$tmp/err" ||
  fail "bench-side-by-side.sh did not name the bad override: $(cat "$tmp/err")"
[ ! -e "$tmp/sbs.jsonl" ] || fail "bench-side-by-side.sh wrote $tmp/sbs.jsonl before refusing SET"
checks=$((checks + 1))
"$py" "$anchors/side_by_side.py" "$anchors/testdata/runs.jsonl" --command "test fixture" >"$tmp/table.md"
diff -u "$anchors/testdata/table.md" "$tmp/table.md" >&2 || fail "side_by_side.py table differs from bench/anchors/testdata/table.md"
checks=$((checks + 1))
printf '{"impl":"msp","workload":"maze-target","mode":"train"}\n' >"$tmp/bad.jsonl"
if "$py" "$anchors/side_by_side.py" "$tmp/bad.jsonl" >/dev/null 2>&1; then fail "side_by_side.py accepted a line without steps_per_s"; fi
checks=$((checks + 1))

# Overrides: equal ones side by side, a row of their own per override set; different ones refused.
row() {  # IMPL SET-JSON STEPS_PER_S
  printf '{"impl":"%s","round":1,"workload":"maze-target","mode":"train","steps_per_s":%s,"set":%s}\n' "$1" "$3" "$2"
}
{
  row msp '{}' 200000.0; row pytorch '{}' 400.0; row libtorch '{}' 500.0
  row msp '{"network.features":20,"batch_size":64}' 300000.0
  row pytorch '{"batch_size":64,"network.features":20}' 600.0
  row libtorch '{"batch_size":64,"network.features":20}' 1000.0
} >"$tmp/sets.jsonl"
"$py" "$anchors/side_by_side.py" "$tmp/sets.jsonl" >"$tmp/sets.md" || fail "side_by_side.py refused equal overrides"
grep -qF '| maze-target | train | — | 200,000 | 400 | 500 | 500x | 400x |' "$tmp/sets.md" ||
  fail "side_by_side.py: no row without overrides: $(cat "$tmp/sets.md")"
grep -qF '| maze-target | train | batch_size=64 network.features=20 | 300,000 | 600 | 1,000 | 500x | 300x |' "$tmp/sets.md" ||
  fail "side_by_side.py: no row of the overrides: $(cat "$tmp/sets.md")"
checks=$((checks + 1))
for mismatch in "msp {} pytorch {\"batch_size\":64}" "libtorch {\"batch_size\":64} pytorch {\"batch_size\":32}"; do
  read -r impl1 set1 impl2 set2 <<<"$mismatch"
  { row "$impl1" "$set1" 200000.0; row "$impl2" "$set2" 400.0; } >"$tmp/mismatch.jsonl"
  set +e
  "$py" "$anchors/side_by_side.py" "$tmp/mismatch.jsonl" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  set -e
  [ "$rc" -ne 0 ] || fail "side_by_side.py put $impl1 $set1 beside $impl2 $set2: $(cat "$tmp/out")"
  grep -qF "maze-target train: the implementations ran with different --set overrides" "$tmp/err" ||
    fail "side_by_side.py did not say why it refused $mismatch: $(cat "$tmp/err")"
  checks=$((checks + 1))
done
# An msp row whose overrides only differ with an anchor's in that the anchor has none is refused too
# (a cell may have rows of several override sets only if every implementation ran each of them).
{ row msp '{}' 200000.0; row msp '{"batch_size":64}' 300000.0; row pytorch '{}' 400.0; } >"$tmp/partial.jsonl"
if "$py" "$anchors/side_by_side.py" "$tmp/partial.jsonl" >/dev/null 2>&1; then
  fail "side_by_side.py accepted batch_size=64 run by msp alone"
fi
checks=$((checks + 1))
printf '{"impl":"msp","workload":"maze-target","mode":"train","steps_per_s":1.0,"set":{"batch_size":"64"}}\n' >"$tmp/badset.jsonl"
if "$py" "$anchors/side_by_side.py" "$tmp/badset.jsonl" >/dev/null 2>&1; then fail "side_by_side.py accepted a set of strings"; fi
checks=$((checks + 1))

echo "check-anchors: $checks passed, 0 failed"

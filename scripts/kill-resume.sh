#!/usr/bin/env bash
# kill -9 at random moments, then resume: the finished run folders must be
# byte-identical to uninterrupted runs with the same seed (docs/reliability.md).
#
# Usage: scripts/kill-resume.sh [KILLS (default 20)] [SEED (default 1)]
#        KILLS for train and experiment each, half as many for demo
# Env:   MSP_BUILD  a build folder with bin/msp and test/jsonl_check (default build/)
#
# Three cases. Each: one uninterrupted reference run, then the same command
# started again and again on another folder and killed (SIGKILL) after a
# random 0..T ms, T the reference run's duration, so kills land at every stage
# (start-up, logging, checkpointing, the final files). Every start resumes the
# folder; one that runs to the end by itself is compared and a new folder
# begun. This goes on until KILLS kills have hit a running msp. After every
# kill every JSON Lines file must hold complete JSON objects only (jsonl_check).
#   train       msp train, a small MazeBase run
#   experiment  msp experiment -j 2, 2 settings x 2 seeds
#   demo        msp experiment over configs/demo.toml's settings (3 settings,
#               features 50, LSTM memory, batches of 64), budget cut to 1500
#               episodes and one seed so that it fits in CI
# Compared byte for byte with the reference: the logs (log.jsonl.zst and
# exploration.jsonl.zst, the default compressed format, in the experiment and
# demo cases; log.jsonl and exploration.jsonl, log.format = "jsonl", in the
# train case), summary.json, config.toml of every run, experiment.toml/.json;
# and every finished run passes `msp log check`. timing.jsonl holds the
# wall-clock figures and is only checked for complete lines. A compressed
# file is checked as its text (jsonl_check reads the frames; bytes after the
# last whole frame count as a torn tail, as an unterminated line does).
# Exit 1 on any difference.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
kills="${1:-20}"
RANDOM="${2:-1}"
build="${MSP_BUILD:-$root/build}"
msp="$build/bin/msp"
check="$build/test/jsonl_check"
for f in "$msp" "$check"; do
  if [ ! -x "$f" ]; then echo "kill-resume: $f is missing (build with tests first)" >&2; exit 2; fi
done
work="$(mktemp -d "${TMPDIR:-/tmp}/msp-kill-resume.XXXXXX")"
trap 'rm -rf "$work"' EXIT

cat >"$work/train.toml" <<'TOML'
env = "mazebase-lightkey"
target_episodes = 2400
batch_size = 16
checkpoint_every = 3
[network]
features = 8
[log]
format = "jsonl"
TOML

cat >"$work/experiment.toml" <<'TOML'
env = "mazebase-lightkey"
target_episodes = 800
batch_size = 16
checkpoint_every = 2
[network]
features = 8
[experiment]
name = "kill"
settings = ["no-selfplay", "memory"]
seeds = [1, 2]
TOML

# configs/demo.toml with a CI-sized budget: every other key as the user has it.
sed -e 's/^target_episodes = .*/target_episodes = 1500/' -e 's/^seeds = .*/seeds = [1]/' \
    -e 's/^checkpoints = .*/checkpoints = [500, 1000, 1500]/' "$root/configs/demo.toml" >"$work/demo.toml"
grep -q '^target_episodes = 1500$' "$work/demo.toml"

total_hits=0
compared=0
total_torn=0
failed=0

# check_folder DIR: every JSON(L) file below DIR is well-formed.
check_folder() {
  local out
  mapfile -t files < <(find "$1" -name '*.jsonl' -o -name '*.jsonl.zst' -o -name 'summary.json' -o -name 'experiment.json')
  [ "${#files[@]}" -eq 0 ] && return 0
  if ! out="$("$check" "${files[@]}")"; then
    echo "$out"
    echo "kill-resume: malformed JSON after a kill in $1" >&2
    return 1
  fi
  local torn
  torn="$(grep -c ': torn:' <<<"$out" || true)"
  total_torn=$((total_torn + torn))
}

# compare REF OUT: the files that must be byte-identical, and no torn line.
compare() {
  local ref="$1" out="$2" n=0
  mapfile -t logs < <(find "$out" -name '*.jsonl' -o -name '*.jsonl.zst')
  if ! "$check" --finished "${logs[@]}" >/dev/null; then
    echo "kill-resume: a finished folder has a torn or malformed line" >&2
    failed=1
  fi
  local run
  while IFS= read -r run; do
    if ! "$msp" log check -q "$(dirname "$run")"; then
      echo "kill-resume: msp log check fails on $(dirname "$run"):" >&2
      "$msp" log check "$(dirname "$run")" >&2 || true
      failed=1
    fi
  done < <(find "$out" -name summary.json)
  while IFS= read -r f; do
    n=$((n + 1))
    if ! cmp -s "$ref/$f" "$out/$f"; then
      echo "kill-resume: $f differs from the uninterrupted run" >&2
      cmp "$ref/$f" "$out/$f" | head -3 >&2 || true
      failed=1
    fi
  done < <(cd "$ref" && find . \( -name log.jsonl -o -name exploration.jsonl -o -name log.jsonl.zst \
                                  -o -name exploration.jsonl.zst -o -name summary.json \
                                  -o -name config.toml -o -name experiment.toml -o -name experiment.json \) | sort)
  [ "$n" -gt 0 ] || failed=1
  compared=$((compared + n))
}

# one_case NAME KILLS CMD...: CMD gets --out DIR appended. Kills land uniformly in
# 0..(the reference run's duration); each restart resumes the folder. When a
# start runs to the end by itself, the folder is compared and a new one begun,
# so kills keep landing at every stage of a run, until KILLS have hit.
one_case() {
  local name="$1" kills="$2"
  shift 2
  local ref="$work/$name-ref" hits=0 starts=0 rounds=0 t_start t_end max_ms
  t_start=$(date +%s%N)
  "$@" --out "$ref" >/dev/null 2>&1
  t_end=$(date +%s%N)
  max_ms=$(( (t_end - t_start) / 1000000 ))
  [ "$max_ms" -ge 50 ] || max_ms=50
  local logs_made
  logs_made="$(cd "$ref" && find . -name 'log.jsonl*' -printf '%f\n' | sort -u | tr '\n' ' ')"
  [ -n "$logs_made" ] || { echo "kill-resume: the reference run of $name wrote no log" >&2; failed=1; }
  echo "== $name: reference run $max_ms ms (logs: $logs_made); kills at random 0..$max_ms ms until $kills have hit"
  local out="$work/$name-killed-0"
  while [ "$hits" -lt "$kills" ] && [ "$starts" -lt $((kills * 4)) ]; do
    starts=$((starts + 1))
    local ms=$(( (RANDOM * 32768 + RANDOM) % max_ms ))
    "$@" --out "$out" >/dev/null 2>&1 &
    local pid=$! state rc=0
    sleep "$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))"
    state="$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null || echo gone)"
    if [ "$state" != gone ] && [ "$state" != Z ]; then
      kill -9 "$pid" 2>/dev/null || true
      hits=$((hits + 1))
      wait "$pid" 2>/dev/null || true
      check_folder "$out" || failed=1
    else
      wait "$pid" || rc=$?
      if [ "$rc" -ne 0 ]; then
        echo "kill-resume: a restart of $name exited with $rc" >&2
        failed=1
        break
      fi
      # It ran to the end by itself: a finished folder to compare.
      check_folder "$out" || failed=1
      compare "$ref" "$out"
      rounds=$((rounds + 1))
      rm -rf "$out"
      out="$work/$name-killed-$rounds"
    fi
  done
  if [ -e "$out" ]; then
    "$@" --out "$out" >/dev/null 2>&1 || { echo "kill-resume: the final resume of $name failed" >&2; failed=1; }
    check_folder "$out" || failed=1
    compare "$ref" "$out"
    rounds=$((rounds + 1))
  fi
  echo "  $hits kills hit a running msp in $starts starts; $rounds finished folders compared"
  [ "$hits" -ge "$kills" ] || { echo "kill-resume: only $hits kills hit" >&2; failed=1; }
  total_hits=$((total_hits + hits))
}

t0=$(date +%s)
one_case train "$kills" "$msp" train -q --config "$work/train.toml"
one_case experiment "$kills" "$msp" experiment -q "$work/experiment.toml" -j 2
one_case demo "$(( (kills + 1) / 2 ))" "$msp" experiment -q "$work/demo.toml" -j 2
echo "kill-resume: $total_hits kills interrupted a running process ($total_torn torn tails seen and truncated on resume); $(( $(date +%s) - t0 )) s"
if [ "$failed" -ne 0 ]; then echo "kill-resume: FAILED" >&2; exit 1; fi
echo "kill-resume: all finished folders are byte-identical to the uninterrupted runs ($compared file comparisons)"

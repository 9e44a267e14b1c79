#!/usr/bin/env bash
# `msp experiment --backend slurm` against a real Slurm: a single-node
# cluster on this machine (scripts/slurm-local.sh), docs/cluster.md.
#
# Usage: scripts/check-slurm.sh
# Env:   MSP_BUILD  a build folder with bin/msp (default build/)
#
# 1. A reference: a small experiment (configs/demo.toml's settings and keys,
#    3 settings x 2 seeds, the budget cut to a few thousand episodes) run
#    locally with `msp experiment -j 2`.
# 2. Cluster up; the same experiment with `--backend slurm --wait`: every
#    run folder's log.jsonl.zst, exploration.jsonl.zst (the compressed bytes:
#    frames end at checkpoints and 32 KiB, never by time), summary.json and config.toml
#    must be byte-identical to the reference; `status` exits 0; then a tiny
#    experiment whose --out holds spaces, quotes, $(...), backticks, # and %
#    must finish with its task output inside that folder and run nothing of
#    the name; cluster down.
# 3. Cluster up again; the experiment submitted into a new folder; `status`
#    exits 5 while it is under way; part-way through, one running task is
#    requeued (scontrol requeue) and another cancelled (scancel); `status`
#    then exits 6 and names the cancelled run failed; the experiment is
#    submitted again (only the failed or unstarted runs may be in the new
#    array), the job script is also submitted once more by hand (duplicated
#    tasks must wait for the run folders' locks), and a third start with
#    --wait waits for all of it: files byte-identical again, `status` exits
#    0, `msp report` works on the folder; cluster down.
# The cluster is stopped whatever happens (trap). Exit 1 on any failed check.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MSP_BUILD:-$root/build}"
msp="$build/bin/msp"
[ -x "$msp" ] || { echo "check-slurm: $msp is missing (build first)" >&2; exit 2; }
work="$(mktemp -d "${TMPDIR:-/tmp}/msp-check-slurm.XXXXXX")"
cluster=""
cleanup() {
  if [ -n "$cluster" ]; then bash "$root/scripts/slurm-local.sh" stop "$cluster" >&2 || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
failed=0
fail() { echo "check-slurm: FAIL: $*" >&2; failed=1; }

start_cluster() {
  local line
  line="$(bash "$root/scripts/slurm-local.sh" start | tail -n 1)"
  eval "$line"
  cluster="$MSP_SLURM_DIR"
}
stop_cluster() {
  bash "$root/scripts/slurm-local.sh" stop "$cluster" >&2
  cluster=""
}

# configs/demo.toml with a CI-sized budget: every other key as the user has it.
# checkpoint_every = 10: checkpoints early and often, so that a task stopped
# part-way has one to resume from.
sed -e 's/^target_episodes = .*/target_episodes = 6000\ncheckpoint_every = 10/' -e 's/^seeds = .*/seeds = [1, 2]/' \
    -e 's/^checkpoints = .*/checkpoints = [1500, 3000, 6000]/' -e 's/^window = .*/window = 500/' \
    "$root/configs/demo.toml" >"$work/exp.toml"
grep -q '^target_episodes = 6000$' "$work/exp.toml"
runs=(no-selfplay/seed-1 no-selfplay/seed-2 selfplay/seed-1 selfplay/seed-2 memory/seed-1 memory/seed-2)

# same DIR: every run's files byte-identical to the reference.
same() {
  local n=0 r f
  for r in "${runs[@]}"; do
    for f in log.jsonl.zst exploration.jsonl.zst summary.json config.toml; do
      if ! cmp -s "$work/local/runs/$r/$f" "$1/runs/$r/$f"; then fail "$1/runs/$r/$f differs from the local run"; fi
      n=$((n + 1))
    done
  done
  echo "check-slurm: $1: $n files compared with the local run"
}

# status_is CODE DIR: `msp experiment status DIR` exits CODE.
status_is() {
  local rc=0
  "$msp" experiment status "$2" >"$work/status.out" 2>"$work/status.err" || rc=$?
  if [ "$rc" != "$1" ]; then
    fail "status $2 exited $rc, expected $1"
    cat "$work/status.out" "$work/status.err" >&2
  fi
}

# pick_running [EXCEPT]: prints an array task of job $job that is running and
# whose run has a checkpoint but no summary yet (not EXCEPT); waits up to 60 s.
pick_running() {
  local i t
  for i in $(seq 1 600); do
    for t in $(squeue -h -r -j "$job" -t RUNNING -o %K 2>/dev/null); do
      [ "$t" = "${1:-}" ] && continue
      local run="$work/slurm2/runs/${runs[$t]}"
      if compgen -G "$run/checkpoints/*.safetensors*" >/dev/null && [ ! -e "$run/summary.json" ]; then
        echo "$t"
        return 0
      fi
    done
    sleep 0.1
  done
  fail "no task of job $job was found running part-way"
  return 1
}

TIMEFORMAT="check-slurm: local reference: ${#runs[@]} runs, %R s wall, %U s user + %S s sys"
time "$msp" experiment -q "$work/exp.toml" --out "$work/local" -j 2

echo "== Slurm: --wait =="
start_cluster
t0=$(date +%s%N)
"$msp" experiment "$work/exp.toml" --out "$work/slurm1" --backend slurm --wait >"$work/job1" 2>"$work/wait1.err" ||
  { fail "--backend slurm --wait exited $?"; cat "$work/wait1.err" >&2; }
t1=$(date +%s%N)
echo "check-slurm: submitted and waited for job $(cat "$work/job1"): $(( (t1 - t0) / 1000000 )) ms"
same "$work/slurm1"
status_is 0 "$work/slurm1"
# A hostile experiment folder (Note [job script quoting], bin/backend_slurm.cpp):
# sbatch must read the script's #SBATCH --output as the very path, and no
# command of the path may run.
printf 'env = "acrobot"\ntarget_episodes = 20\n[experiment]\nname = "hostile"\nsettings = ["no-selfplay"]\nseeds = [1]\n' \
  >"$work/hostile.toml"
hostile="$work/we ird 'q' \"dq\" \$(touch $work/PWNED) \`touch $work/PWNED\` #h %A %% ;s"
"$msp" experiment -q "$work/hostile.toml" --out "$hostile" --backend slurm --wait >/dev/null ||
  fail "the experiment in a hostile folder exited $?"
[ -e "$hostile/runs/no-selfplay/seed-1/summary.json" ] || fail "the run in the hostile folder did not finish"
compgen -G "$hostile/slurm/*_0.out" >/dev/null || fail "Slurm's task output is not in the hostile folder: $(ls "$hostile/slurm")"
[ ! -e "$work/PWNED" ] || fail "a command of the folder name ran"
echo "check-slurm: a hostile --out: run finished, task output in its folder, nothing ran"
stop_cluster

echo "== Slurm: requeue, cancel, resubmit =="
start_cluster
job="$("$msp" experiment -q "$work/exp.toml" --out "$work/slurm2" --backend slurm)"
status_is 5 "$work/slurm2"
requeued="$(pick_running)"
scontrol requeue "${job}_$requeued"
echo "check-slurm: requeued ${job}_$requeued (${runs[$requeued]}) part-way"
cancelled="$(pick_running "$requeued")"
scancel "${job}_$cancelled"
echo "check-slurm: cancelled ${job}_$cancelled (${runs[$cancelled]}) part-way"
for _ in $(seq 1 100); do
  squeue -h -r -j "$job" -t all -o "%K %T" | grep -qx "$cancelled CANCELLED" && break
  sleep 0.1
done
status_is 6 "$work/slurm2"
grep -Eq "^${runs[$cancelled]} +failed .*CANCELLED" "$work/status.out" ||
  { fail "status does not show the cancelled run"; cat "$work/status.out" >&2; }
# Runs that need a new submission now: exactly what the next array may hold.
need="$(awk 'NR > 1 && ($2 == "failed" || $2 == "unstarted") { print NR - 2 }' "$work/status.out" | paste -sd, -)"
job2="$("$msp" experiment -q "$work/exp.toml" --out "$work/slurm2" --backend slurm)"
array="$(sed -n 's/^#SBATCH --array=//p' "$work/slurm2/slurm.sbatch")"
expanded="$(echo "$array" | tr ',' '\n' | awk -F- '{ if (NF == 2) for (i = $1; i <= $2; i++) print i; else print $1 }' | paste -sd, -)"
[ "$expanded" = "$need" ] || fail "the resubmission's array is '$array', expected the failed or unstarted runs '$need'"
echo "check-slurm: resubmitted runs $need as job $job2"
job3="$(sbatch --parsable "$work/slurm2/slurm.sbatch")"
echo "check-slurm: submitted the job script again by hand: job $job3 (duplicated tasks)"
rc=0
"$msp" experiment -q "$work/exp.toml" --out "$work/slurm2" --backend slurm --wait >/dev/null || rc=$?
[ "$rc" = 0 ] || fail "the final --wait exited $rc"
same "$work/slurm2"
status_is 0 "$work/slurm2"
log="$work/slurm2/runs/${runs[$requeued]}/slurm.log"
grep -q "task ${job}_$requeued started .*(restart 1)" "$log" || fail "the requeued task did not run again ($log: $(cat "$log"))"
"$msp" report -q "$work/slurm2" --no-figures || fail "msp report exited $?"
[ -s "$work/slurm2/report.md" ] || fail "no report.md"
stop_cluster

if [ "$failed" != 0 ]; then echo "check-slurm: FAILED" >&2; exit 1; fi
echo "check-slurm: all checks passed"

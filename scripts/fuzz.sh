#!/usr/bin/env bash
# Builds the libFuzzer targets of test/fuzz/ (clang, ASan + UBSan) in their own
# folder and runs each for a bounded time, starting from the corpora committed
# in test/fuzz/corpus/<target>/, the saved regressions of
# test/fuzz/regressions/<target>/, configs/*.toml (fuzz_config) and
# checkpoints and a weight file written by msp's own writers (fuzz_seeds, fresh
# each run, so they always have the current format).
#
# Usage: scripts/fuzz.sh [--target NAME]... [--update-corpus]
#                        [SECONDS_PER_TARGET (default 60)] [TARGETS_AT_ONCE (default: cores)]
#   --target NAME     run only this target (repeatable; default: all four)
#   --update-corpus   after the run, minimise the committed corpus together with
#                     everything found so far (libFuzzer -merge=1) and write
#                     the result to test/fuzz/corpus/<target>/ (commit it)
# Env:   MSP_FUZZ_BUILD  build folder (default build-fuzz/)
#
# Inputs the fuzzers find accumulate in BUILD/corpus/<target>/ across runs
# (the committed corpus is only read, unless --update-corpus). A long campaign
# is several runs, each under `nice -n 19` (test/fuzz/README.md).
#
# Prints one line per target (executions, executions/s, corpus size). A
# crash, leak, sanitizer report, timeout or uncaught exception fails the script; the input that caused it is kept in BUILD/findings/<target>/ —
# add it to test/fuzz/regressions/<target>/ and fix the code
# (docs/reliability.md).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
all_targets=(fuzz_checkpoint fuzz_config fuzz_trace fuzz_mazebase_items)
targets=()
update=0
positional=()
while [ $# -gt 0 ]; do
  case "$1" in
    --target)
      [ $# -ge 2 ] || { echo "fuzz: --target needs a name" >&2; exit 2; }
      [[ " ${all_targets[*]} " == *" $2 "* ]] || { echo "fuzz: unknown target '$2' (${all_targets[*]})" >&2; exit 2; }
      targets+=("$2"); shift 2 ;;
    --update-corpus) update=1; shift ;;
    -h|--help) sed -n '2,25p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "fuzz: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) positional+=("$1"); shift ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=("${all_targets[@]}")
seconds="${positional[0]:-60}"
parallel="${positional[1]:-$(nproc 2>/dev/null || echo 2)}"
# (0 would be libFuzzer's "no time limit".)
[[ "$seconds" =~ ^[1-9][0-9]*$ && "$parallel" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz: SECONDS and TARGETS_AT_ONCE must be positive whole numbers" >&2; exit 2; }
build="${MSP_FUZZ_BUILD:-$root/build-fuzz}"

# -max_len per target. A checkpoint of fuzz_seeds' small trainer is 71 KB (the
# six random-generator states, as text, are most of it); below that length
# every checkpoint is cut short and fails the safetensors length check, and
# Checkpoint::from_bytes and Trainer::load_checkpoint are never reached. The
# configuration and trace loaders take 256 KB: a 16 KB cap kept TOML nested
# 9,000 deep (18 KB) out of reach, and the stack overflow it caused in the
# flattener went unfound (docs/reliability.md, "Hostile input"). libFuzzer
# grows lengths gradually (-len_control), so most inputs stay small.
max_len() {
  case "$1" in
    fuzz_checkpoint) echo 81920 ;;
    fuzz_config | fuzz_trace) echo 262144 ;;
    *) echo 16384 ;;
  esac
}

cxx="$(command -v clang++ || command -v clang++-14 || true)"
if [ -z "$cxx" ]; then
  echo "fuzz: clang++ not found (scripts/install-deps.sh installs clang and libclang-rt-14-dev)" >&2
  exit 2
fi
# A folder configured before is used as it is; a new one gets the fuzz targets
# only, at OSS-Fuzz's flags (-O1, line tables for the reports) and as a unity
# build (MSP_UNITY): it is built for one run.
if [ -f "$build/CMakeCache.txt" ]; then
  grep -q '^MSP_FUZZ:BOOL=ON' "$build/CMakeCache.txt" || { echo "fuzz: $build is not configured with MSP_FUZZ=ON" >&2; exit 2; }
else
  # The `fuzz` preset of CMakePresets.json, in BUILD (and with the clang found here).
  cmake -S "$root" --preset fuzz -B "$build" -DCMAKE_CXX_COMPILER="$cxx" >/dev/null
fi
cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)" --target "${targets[@]}" fuzz_seeds

# Seeds made fresh each run; the committed corpus and the regressions are read
# where they are.
seeds="$build/seeds"
rm -rf "$seeds"
"$build/test/fuzz/fuzz_seeds" "$seeds"
mv "$seeds/checkpoint" "$seeds/fuzz_checkpoint"
mkdir -p "$seeds/fuzz_config" && cp "$root"/configs/*.toml "$seeds/fuzz_config/"
inputs() {  # the read-only input folders of target $1 that exist
  local d
  for d in "$root/test/fuzz/corpus/$1" "$root/test/fuzz/regressions/$1" "$seeds/$1"; do
    if [ -d "$d" ]; then echo "$d"; fi
  done
}

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
run_one() {
  local t="$1"
  mkdir -p "$build/corpus/$t" "$build/findings/$t"
  mapfile -t dirs < <(inputs "$t")
  # The first folder is the one libFuzzer adds new inputs to.
  "$build/test/fuzz/$t" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 -max_len="$(max_len "$t")" \
      -print_final_stats=1 -artifact_prefix="$build/findings/$t/" \
      "$build/corpus/$t" "${dirs[@]}" >"$build/$t.log" 2>&1
}

pids=()
status=0
for t in "${targets[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$parallel" ]; do wait -n || true; done
  run_one "$t" &
  pids+=("$!")
done
results=()
for i in "${!targets[@]}"; do
  if wait "${pids[$i]}"; then results+=(ok); else results+=(FAILED); status=1; fi
done

# Note [updating the corpus]: -merge=1 keeps, smallest first, the inputs that
# add coverage features, from the committed corpus and the working corpus
# alike (file names are the SHA-1 of the content), so the committed folder
# stays minimal and only grows where the run reached new code. The fresh
# seeds take part too: a checkpoint in the current format stays in the
# corpus. Regressions are not merged in; they are kept and replayed on their
# own. fuzz_checkpoint is merged on edges alone (-use_counters=0): on hit
# counts too, most of its large mutated checkpoints count as new and its
# corpus came to 594 files, 22 MB; on edges, 235 files, 3.3 MB, with the same
# edges covered.
merge_flags() {
  case "$1" in
    fuzz_checkpoint) echo -use_counters=0 ;;
    *) echo -use_counters=1 ;;
  esac
}
if [ "$update" = 1 ]; then
  for i in "${!targets[@]}"; do
    t="${targets[$i]}"
    [ "${results[$i]}" = ok ] || continue
    merged="$build/merge/$t"
    rm -rf "$merged" && mkdir -p "$merged" "$root/test/fuzz/corpus/$t"
    from=("$root/test/fuzz/corpus/$t" "$build/corpus/$t")
    if [ -d "$seeds/$t" ]; then from+=("$seeds/$t"); fi
    "$build/test/fuzz/$t" -merge=1 "$(merge_flags "$t")" -timeout=30 -rss_limit_mb=2048 -max_len="$(max_len "$t")" \
        "$merged" "${from[@]}" >"$build/$t.merge.log" 2>&1 || { echo "fuzz: merging $t failed, see $build/$t.merge.log" >&2; status=1; continue; }
    find "$root/test/fuzz/corpus/$t" -type f -delete
    cp "$merged"/* "$root/test/fuzz/corpus/$t/"
  done
fi

printf '%-22s %8s %14s %10s %8s\n' target result executions "exec/s" corpus
for i in "${!targets[@]}"; do
  t="${targets[$i]}"
  execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$t.log" | awk '{print $2}' | tail -1)"
  rate="$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$build/$t.log" | awk '{print $2}' | tail -1)"
  if [ "$update" = 1 ]; then corpus_dir="$root/test/fuzz/corpus/$t"; else corpus_dir="$build/corpus/$t"; fi
  corpus="$(find "$corpus_dir" -type f | wc -l)"
  printf '%-22s %8s %14s %10s %8s\n' "$t" "${results[$i]}" "${execs:-?}" "${rate:-?}" "$corpus"
  if [ "${results[$i]}" != ok ]; then
    echo "---- $t: end of $build/$t.log ----"
    tail -n 60 "$build/$t.log"
    echo "---- inputs kept in $build/findings/$t/ ----"
    ls -la "$build/findings/$t/"
  fi
done
if [ "$update" = 1 ]; then echo "corpus: test/fuzz/corpus/<target>/ updated (minimised); commit it"; fi
exit "$status"

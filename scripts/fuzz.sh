#!/usr/bin/env bash
# Builds the libFuzzer targets of test/fuzz/ (clang, ASan + UBSan) in their own
# folder and runs each for a bounded time over a seed corpus made from real
# files: configs/*.toml, the golden traces of ../shared/reference (cut small),
# checkpoints and a weight file written by msp's own writers, and the saved
# regressions of test/fuzz/regressions/<target>/.
#
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [TARGETS_AT_ONCE (default: cores)]
# Env:   MSP_FUZZ_BUILD  build folder (default build-fuzz/)
#        MSP_SHARED      the shared/ folder (default ../shared)
#
# Prints one line per target (executions, executions/s, corpus size). A crash,
# leak, sanitizer report, timeout or uncaught exception fails the script; the
# input that caused it is kept in BUILD/findings/<target>/ — add it to
# test/fuzz/regressions/<target>/ and fix the code (docs/reliability.md).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
parallel="${2:-$(nproc 2>/dev/null || echo 2)}"
build="${MSP_FUZZ_BUILD:-$root/build-fuzz}"
shared="${MSP_SHARED:-$root/../shared}"
targets=(fuzz_checkpoint fuzz_config fuzz_trace fuzz_mazebase_items)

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
  cmake -S "$root" -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" -DMSP_UNITY=ON \
        -DMSP_FUZZ=ON -DMSP_BUILD_TESTS=OFF -DMSP_BUILD_BENCH=OFF >/dev/null
fi
cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)" --target "${targets[@]}" fuzz_seeds

# Seeds: rebuilt every time from the real files; the working corpus (what the
# fuzzer found interesting so far) accumulates in BUILD/corpus/<target>/.
seeds="$build/seeds"
rm -rf "$seeds"
"$build/test/fuzz/fuzz_seeds" "$shared" "$seeds"
mkdir -p "$seeds/config" && cp "$root"/configs/*.toml "$seeds/config/"
mv "$seeds/checkpoint" "$seeds/fuzz_checkpoint"
mv "$seeds/config" "$seeds/fuzz_config"
mv "$seeds/trace" "$seeds/fuzz_trace"
mv "$seeds/items" "$seeds/fuzz_mazebase_items"
for t in "${targets[@]}"; do
  if [ -d "$root/test/fuzz/regressions/$t" ]; then cp "$root/test/fuzz/regressions/$t"/* "$seeds/$t/" 2>/dev/null || true; fi
done

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
run_one() {
  local t="$1"
  mkdir -p "$build/corpus/$t" "$build/findings/$t"
  # -max_len: the largest seed (a checkpoint) is a few KB; bigger inputs only slow things down.
  "$build/test/fuzz/$t" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 -max_len=16384 \
      -print_final_stats=1 -artifact_prefix="$build/findings/$t/" \
      "$build/corpus/$t" "$seeds/$t" >"$build/$t.log" 2>&1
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

printf '%-22s %8s %14s %10s %8s\n' target result executions "exec/s" corpus
for i in "${!targets[@]}"; do
  t="${targets[$i]}"
  execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$t.log" | awk '{print $2}' | tail -1)"
  rate="$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$build/$t.log" | awk '{print $2}' | tail -1)"
  corpus="$(find "$build/corpus/$t" -type f | wc -l)"
  printf '%-22s %8s %14s %10s %8s\n' "$t" "${results[$i]}" "${execs:-?}" "${rate:-?}" "$corpus"
  if [ "${results[$i]}" != ok ]; then
    echo "---- $t: end of $build/$t.log ----"
    tail -n 60 "$build/$t.log"
    echo "---- inputs kept in $build/findings/$t/ ----"
    ls -la "$build/findings/$t/"
  fi
done
exit "$status"

#!/usr/bin/env bash
# The LibTorch comparison end to end (docs/performance.md, "Against LibTorch
# 1.13"): installs an existing msp build into a prefix, builds msp_step
# against it with find_package(msp) and torch_step against Debian's LibTorch
# 1.13 (libtorch-dev; scripts/install-anchor-deps.sh), then runs compare.py,
# which prints the table. Nothing of msp is recompiled.
# Usage: bench/libtorch_compare/run.sh [MSP_BUILD_DIR] [compare.py options, e.g. --rounds 9]
#   MSP_BUILD_DIR defaults to build/ (scripts/build.sh); the comparison's own
#   build stays in build-libtorch-compare/ for the next run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$root/build"
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then build="$1"; shift; fi
build="$(cd "$build" && pwd)"
[ -f "$build/CMakeCache.txt" ] || { echo "run.sh: $build is not a configured msp build" >&2; exit 1; }
out="$root/build-libtorch-compare"
prefix="$out/prefix"
mkdir -p "$out"
rm -rf "$prefix"
cmake --install "$build" --prefix "$prefix" >"$out/install.log" 2>&1 \
  || { cat "$out/install.log"; echo "run.sh: cmake --install $build failed (build it fully first)" >&2; exit 1; }
cmake -S "$root/bench/libtorch_compare" -B "$out/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$out/build" -j 2 >/dev/null
exec /usr/bin/python3 "$root/bench/libtorch_compare/compare.py" \
  --msp-step "$out/build/msp_step" --torch-step "$out/build/torch_step" "$@"

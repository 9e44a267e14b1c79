#!/usr/bin/env bash
# Configures and builds msp into a build folder (default: build/) with the
# release preset.
# Usage: scripts/build.sh [BUILD_DIR] [extra cmake -D options...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
shift || true
jobs="$(nproc 2>/dev/null || echo 2)"
werror=OFF
if [ "${CI:-}" = "true" ]; then werror=ON; fi
# The `release` preset of CMakePresets.json, in BUILD_DIR; -Werror is CI's
# choice, not the preset's.
cmake -S "$root" --preset release -B "$build" -DMSP_WERROR="$werror" "$@" >/dev/null
cmake --build "$build" -j "$jobs"

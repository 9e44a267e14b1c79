#!/usr/bin/env bash
# The README's test command: installs dependencies, builds (Release) and runs
# the whole test suite with CTest. Idempotent; incremental when built.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/install-deps.sh
bash scripts/build.sh "$root/build"
ctest --test-dir "$root/build" --output-on-failure -j "$(nproc 2>/dev/null || echo 2)"

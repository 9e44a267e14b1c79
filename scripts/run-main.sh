#!/usr/bin/env bash
# The README's main job: installs dependencies, builds (Release) and runs
# msp's real work. Idempotent; incremental when built.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/install-deps.sh
bash scripts/build.sh "$root/build"
# Until the self-play experiment runner lands, the main job is the autograd's
# gradient-check self-test followed by a replay of the golden environment
# traces: both do real work and fail loudly on any mismatch.
"$root/build/bin/msp" selftest
shared="${MSP_SHARED:-$root/../shared}"
for trace in "$shared"/reference/classic_control_traces.json "$shared"/reference/mazebase_lightkey_traces.json; do
  [ -f "$trace" ] && "$root/build/bin/msp" env replay "$trace"
done

#!/usr/bin/env bash
# The README's main job: installs dependencies, builds (Release), runs the
# demo experiment (MazeBase: no-selfplay / selfplay / memory x 3 seeds,
# configs/demo.toml) on all cores and writes its report to runs/demo/report.md.
# Idempotent: a finished experiment is not run again (delete runs/demo to
# start over); an interrupted one resumes exactly where it stopped.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/install-deps.sh
bash scripts/build.sh "$root/build"
"$root/build/bin/msp" experiment configs/demo.toml --out runs/demo
"$root/build/bin/msp" report runs/demo
echo "report: $root/runs/demo/report.md"

#!/usr/bin/env bash
# Runs clang-tidy 14 with the repository's .clang-tidy over the libraries and
# bin/ (every tracked .cpp of io/ autograd/ nn/ envs/ selfplay/ experiments/
# reports/ bin/ python/src/, and the headers they include), with the compile
# commands of a configured build, on all cores. Fails on any finding
# (WarningsAsErrors: '*').
#
# Usage: scripts/check-tidy.sh [BUILD_DIR (default build/)] [FILE...]
#        scripts/check-tidy.sh --self-test   show that the check fails on
#                         test/style/fixtures/tidy_bad.cpp and passes on
#                         test/style/fixtures/tidy_good.cpp
# Note [tidy and GCC flags]: the compile commands are GCC's. clang does not know
# some of its warning flags (-Wno-restrict, -Wno-subobject-linkage), and with
# -Werror an unknown flag is an error; -Wno-unknown-warning-option silences
# exactly that and nothing else.
# Note [per-folder tidy rules]: a file is checked with the .clang-tidy nearest
# to it, so io/ nn/ envs/ selfplay/ experiments/ and reports/ add their
# function-size rule to the top one (InheritParentConfig). --config-file would read the top file alone and
# skip theirs; it is used only for the fixtures, which have no folder rule.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tidy="$(command -v clang-tidy-14 || command -v clang-tidy || true)"
if [ -z "$tidy" ]; then
  echo "check-tidy: clang-tidy not found (scripts/install-deps.sh installs it)" >&2
  exit 2
fi
jobs="$(nproc 2>/dev/null || echo 2)"
config="$root/.clang-tidy"

if [ "${1:-}" = "--self-test" ]; then
  fixtures=test/style/fixtures
  if "$tidy" --quiet --config-file="$config" "$fixtures/tidy_bad.cpp" -- -std=c++20 >/dev/null 2>&1; then
    echo "check-tidy self-test: FAILED: $fixtures/tidy_bad.cpp was accepted" >&2; exit 1
  fi
  if ! "$tidy" --quiet --config-file="$config" "$fixtures/tidy_good.cpp" -- -std=c++20 >/dev/null 2>&1; then
    echo "check-tidy self-test: FAILED: $fixtures/tidy_good.cpp was rejected:" >&2
    "$tidy" --quiet --config-file="$config" "$fixtures/tidy_good.cpp" -- -std=c++20 >&2 || true
    exit 1
  fi
  echo "check-tidy self-test: passed (rejects tidy_bad.cpp, accepts tidy_good.cpp)"
  exit 0
fi

build="${1:-$root/build}"
shift || true
if [ ! -f "$build/compile_commands.json" ]; then
  echo "check-tidy: $build/compile_commands.json not found; configure a build first (cmake --preset release)" >&2
  exit 2
fi
if [ "$#" -gt 0 ]; then files=("$@"); else
  mapfile -t files < <(git ls-files -- 'io/*.cpp' 'autograd/*.cpp' 'nn/*.cpp' 'envs/*.cpp' 'selfplay/*.cpp' 'experiments/*.cpp' \
                         'reports/*.cpp' 'bin/*.cpp' 'python/src/*.cpp')
fi

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
start=$(date +%s)
# One clang-tidy per file, $jobs at a time; each writes its findings to its own
# file so that parallel output does not interleave.
printf '%s\n' "${files[@]}" | xargs -P "$jobs" -I{} sh -c \
  '"$1" --quiet -p "$2" --extra-arg=-Wno-unknown-warning-option "$3" \
     >"$4/$(echo "$3" | tr / _).log" 2>&1 || echo "$3" >>"$4/failed"' _ "$tidy" "$build" {} "$out"
elapsed=$(( $(date +%s) - start ))
if [ -s "$out/failed" ]; then
  for f in $(sort "$out/failed"); do
    grep -E 'warning:|error:' -A3 "$out/$(echo "$f" | tr / _).log" || cat "$out/$(echo "$f" | tr / _).log"
  done
  echo "check-tidy: findings in $(wc -l <"$out/failed") of ${#files[@]} files (${elapsed} s)" >&2
  exit 1
fi
echo "check-tidy: ${#files[@]} files clean (${elapsed} s, $jobs at a time)"

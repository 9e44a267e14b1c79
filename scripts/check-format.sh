#!/usr/bin/env bash
# Fails when a tracked C++ file differs from what clang-format 14 makes of it
# with the repository's .clang-format. Prints each file that needs it and the
# command that fixes it.
#
# Usage: scripts/check-format.sh            check every tracked *.h / *.cpp
#        scripts/check-format.sh FILE...    check these files
#        scripts/check-format.sh --fix      reformat every tracked file in place
#        scripts/check-format.sh --self-test  show that the check fails on
#                                  test/style/fixtures/unformatted.cpp and passes
#                                  on test/style/fixtures/formatted.cpp
# The fixtures are not part of the tree check.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
fmt="$(command -v clang-format-14 || command -v clang-format || true)"
if [ -z "$fmt" ]; then
  echo "check-format: clang-format not found (scripts/install-deps.sh installs it)" >&2
  exit 2
fi

tracked() { git ls-files -- '*.h' '*.cpp' ':!:test/style/fixtures/*'; }

check() {  # check FILE...: 0 when all are formatted
  local bad=0 f
  for f in "$@"; do
    if ! "$fmt" --style=file --dry-run --Werror "$f" >/dev/null 2>&1; then
      echo "check-format: $f is not formatted (fix: $fmt -i --style=file $f)"
      bad=1
    fi
  done
  return "$bad"
}

case "${1:-}" in
  --fix)
    tracked | xargs -r "$fmt" -i --style=file
    exit 0 ;;
  --self-test)
    fixtures=test/style/fixtures
    # The fixtures take their style from the repository's .clang-format.
    if check "$fixtures/unformatted.cpp" >/dev/null; then
      echo "check-format self-test: FAILED: $fixtures/unformatted.cpp was accepted" >&2; exit 1
    fi
    if ! check "$fixtures/formatted.cpp"; then
      echo "check-format self-test: FAILED: $fixtures/formatted.cpp was rejected" >&2; exit 1
    fi
    echo "check-format self-test: passed (rejects unformatted.cpp, accepts formatted.cpp)"
    exit 0 ;;
esac

if [ "$#" -gt 0 ]; then files=("$@"); else mapfile -t files < <(tracked); fi
if check "${files[@]}"; then
  echo "check-format: ${#files[@]} files formatted"
else
  echo "check-format: run 'bash scripts/check-format.sh --fix' to reformat" >&2
  exit 1
fi

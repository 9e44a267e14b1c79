#!/usr/bin/env bash
# Installs msp's build and test dependencies from Debian 12 packages.
# Idempotent and quick when everything is present: apt runs only when a
# package is missing. Needs root (or sudo) for the install itself.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libsuitesparse-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libtomlplusplus-dev libfmt-dev zlib1g-dev
  libzstd-dev zstd           # compressed run logs and checkpoints (io/zstd.h); the zstd tool reads them
  gnuplot-nox
  clang libclang-rt-14-dev   # libFuzzer + the sanitizer runtimes (scripts/fuzz.sh)
  clang-format clang-tidy    # scripts/check-format.sh, scripts/check-tidy.sh
  python3                    # scripts/check-anchors.sh (standard library only)
  python3-dev pybind11-dev   # the msp Python module (python/, docs/python.md)
  python3-numpy python3-pytest python3-pandas   # its tests (test/python/) and docs/python.md
  python3-zstandard          # pandas reads log.jsonl.zst (docs/report.md)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"

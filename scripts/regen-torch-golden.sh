#!/usr/bin/env bash
# Recomputes test/data/reference/torch_golden.json with Debian's PyTorch and
# checks the committed values (scripts/regen-torch-golden.py; arguments are
# passed on, e.g. --write /tmp/torch_golden.json).
#
# Installs python3-torch with apt-get if `import torch` fails (needs root).
# Installing it pulls in OpenBLAS, whose higher-priority alternative then
# takes over libblas.so.3 / liblapack.so.3 system-wide; this script switches
# both back to the reference (netlib) BLAS/LAPACK that msp's own binaries
# load. torch loads libblas.so.3 through the same alternative, so it then
# runs on netlib too (either BLAS reproduces the file to 1e-12; figures in
# test/data/reference/README.md).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# Debian's python3-torch is installed for the system interpreter, not for a
# pyenv or virtualenv python3 that may come first on PATH.
py=/usr/bin/python3

if ! "$py" -c 'import torch' 2>/dev/null; then
  echo "regen-torch-golden: installing python3-torch (apt-get)" >&2
  if [ "$(id -u)" != 0 ]; then
    echo "regen-torch-golden: python3-torch is missing and this is not root; install it with apt-get" >&2
    exit 2
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q python3-torch >/dev/null
fi

# Keep netlib as the system BLAS/LAPACK (a no-op when it already is).
arch="$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)"
for pair in blas/libblas.so.3 lapack/liblapack.so.3; do
  name="${pair#*/}-$arch"
  netlib="/usr/lib/$arch/$pair"
  if [ -e "$netlib" ] && update-alternatives --query "$name" >/dev/null 2>&1; then
    current="$(update-alternatives --query "$name" | sed -n 's/^Value: //p')"
    if [ "$current" != "$netlib" ]; then
      if [ "$(id -u)" = 0 ]; then
        update-alternatives --set "$name" "$netlib" >/dev/null
        echo "regen-torch-golden: $name switched back to $netlib (was $current)" >&2
      else
        echo "regen-torch-golden: note: $name points to $current, not netlib" >&2
      fi
    fi
  fi
done

exec "$py" "$root/scripts/regen-torch-golden.py" "$@"

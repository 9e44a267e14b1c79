#!/usr/bin/env bash
# Installs what the speed anchors of bench/anchors need (docs/performance.md,
# "The anchors"), from Debian 12 packages: PyTorch for Python
# (python3-torch, python3-numpy), LibTorch for C++ (libtorch-dev, with cmake
# and g++), and OpenBLAS built for OpenMP (libopenblas0-openmp), which the
# anchors use through LD_LIBRARY_PATH. None of them is a dependency of msp.
# Idempotent: apt runs only when a package is missing. Needs root (or sudo).
#
# Note [the system BLAS stays netlib]
# Installing an OpenBLAS package makes it the `libblas.so.3` /
# `liblapack.so.3` alternative (higher priority than netlib's reference
# BLAS). msp links SuiteSparse, which calls whatever `libblas.so.3` is; a
# different BLAS changes summation orders and so the last bits of results
# that msp's tests compare. This script therefore sets both alternatives back
# to Debian's netlib libraries after every run, so that msp's own build and
# tests see the machine as scripts/install-deps.sh leaves it. The anchors do
# not depend on that setting: scripts/bench-side-by-side.sh names their BLAS
# explicitly (LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-openmp), and
# every JSON line they print records it. The OpenMP build, not
# libopenblas0-pthread: only it obeys torch.set_num_threads / at::set_num_threads.
set -euo pipefail

packages=(python3 python3-torch python3-numpy libtorch-dev cmake g++ libopenblas0-openmp)

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-anchor-deps: all ${#packages[@]} packages present"
else
  echo "install-anchor-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Note [the system BLAS stays netlib].
arch_dir=/usr/lib/x86_64-linux-gnu
for pair in "libblas.so.3 blas" "liblapack.so.3 lapack"; do
  read -r lib dir <<<"$pair"
  name="$lib-x86_64-linux-gnu"
  netlib="$arch_dir/$dir/$lib"  # Debian's libblas3 / liblapack3
  if [ ! -e "$netlib" ]; then
    echo "install-anchor-deps: $netlib missing: leaving the $lib alternative as it is" >&2
    continue
  fi
  current="$(readlink -f "$arch_dir/$lib" 2>/dev/null || true)"
  if [ "$current" != "$(readlink -f "$netlib")" ]; then
    "${sudo_cmd[@]}" update-alternatives --set "$name" "$netlib" >/dev/null
    echo "install-anchor-deps: $lib -> $netlib (was $current)"
  fi
done
echo "install-anchor-deps: system libblas.so.3 = $(readlink -f "$arch_dir/libblas.so.3"), liblapack.so.3 = $(readlink -f "$arch_dir/liblapack.so.3")"

#!/usr/bin/env bash
# The installed library, checked the way a user meets it (issue #18):
#   1. `cmake --install` of an existing build into a temporary prefix (with
#      the docs/ and examples/ paths the README names under share/doc/msp), then
#      every project in examples/ configured with find_package(msp) alone,
#      built and run (each checks its own result and exits non-zero on
#      failure); the package's components, version check and errors;
#   2. programs built with the pkg-config files alone, run (one of them over
#      the experiments and reports components); their Cflags carry
#      -std=c++20, and a consumer compiled as C++17 stops at msp's #error;
#   3. a configure with MSP_LIBRARIES_ONLY=ON while CLI11, fmt, toml++,
#      GoogleTest and Google Benchmark are hidden from find_package;
#   4. `cpack -G DEB` (four packages: Note [deb split]), the library package
#      alone (no program, no fmt or toml++; a dense example builds), then all
#      four, the examples against /usr, `dpkg -r`, and no file left behind.
# In 1 and 4, when the build has the Python module, `import msp` from the
# installed package (test/python/test_install.py asserts msp.__file__).
# Reuses the build (default build/, e.g. the Release build of
# scripts/run-tests.sh); nothing of msp is recompiled. Step 4 needs root (or
# passwordless sudo) and refuses to run if a package named msp is installed.
# Usage: scripts/check-install.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
jobs="$(nproc 2>/dev/null || echo 2)"
fail() { echo "check-install: FAILED: $*" >&2; exit 1; }
[ -f "$build/CMakeCache.txt" ] || fail "$build is not a configured build (run scripts/build.sh first)"
[ -x "$build/bin/msp" ] || fail "$build/bin/msp is missing (build it first)"

work="$(mktemp -d "${TMPDIR:-/tmp}/msp-check-install.XXXXXX")"
sudo_cmd=()
deb_installed=0
# The packages cpack makes (Note [deb split]), the library package first.
deb_packages=(libmsp-dev libmsp-experiments-dev msp python3-msp)
cleanup() {
  if [ "$deb_installed" = 1 ]; then "${sudo_cmd[@]}" dpkg -r "${deb_packages[@]}" >/dev/null 2>&1 || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

# build_examples LABEL [CMAKE_PREFIX_PATH]: configure and build every example
# (as many at a time as there are cores: each is one translation unit), then
# run each; every example prints its result and exits non-zero on failure.
build_examples() {
  local label="$1" prefix_path="${2:-}" dir name out running=0
  local names=()
  for dir in "$root"/examples/*/; do
    [ -f "$dir/CMakeLists.txt" ] || continue
    name="$(basename "$dir")"
    names+=("$name")
    out="$work/$label/$name"
    mkdir -p "$work/$label"
    ( cmake -S "$dir" -B "$out" -DCMAKE_BUILD_TYPE=Release ${prefix_path:+-DCMAKE_PREFIX_PATH="$prefix_path"} \
        && cmake --build "$out" ) >"$out.log" 2>&1 &
    running=$((running + 1))
    if [ "$running" -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
  done
  wait || true
  for name in "${names[@]}"; do
    out="$work/$label/$name"
    [ -x "$out/$name" ] || { cat "$out.log"; fail "examples/$name does not build ($label)"; }
    "$out/$name" || fail "examples/$name failed its own check ($label)"
  done
}

# check_python LABEL MODULE_DIR [PYTHONPATH]: test/python/test_install.py with
# the build's interpreter: `import msp` must load MODULE_DIR's package, and it
# must work. No bytecode is written (the .deb's files must stay its own).
python_exe="$(sed -n 's/^MSP_PYTHON_EXECUTABLE:INTERNAL=//p' "$build/CMakeCache.txt")"
python_dir="$(sed -n 's/^MSP_PYTHON_INSTALL_DIR:STRING=//p' "$build/CMakeCache.txt")"
check_python() {
  local label="$1" dir="$2" path="${3:-}"
  if [ -z "$python_exe" ]; then echo "python ($label): this build has no Python module; not checked"; return; fi
  [ -f "$dir/__init__.py" ] && compgen -G "$dir/_msp*.so" >/dev/null || fail "$label: no msp Python package in $dir"
  (cd "$work" && env -u PYTHONPATH ${path:+PYTHONPATH="$path"} MSP_EXPECT_MODULE_DIR="$dir" PYTHONDONTWRITEBYTECODE=1 \
     "$python_exe" -m pytest -q -p no:cacheprovider -p no:hypothesispytest "$root/test/python/test_install.py") >"$work/python-$label.log" 2>&1 \
    || { cat "$work/python-$label.log"; fail "import msp from $dir ($label)"; }
  echo "python ($label): import msp from $dir: ok"
}

echo "== 1. cmake --install into a temporary prefix; the examples against it"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in bin/msp lib/cmake/msp/mspConfig.cmake lib/cmake/msp/mspConfigVersion.cmake \
         lib/cmake/msp/FindSuiteSparse.cmake lib/pkgconfig/msp.pc include/msp/nn/nn.h \
         include/msp/nn/optim/adam.h include/msp/autograd/allocator.h lib/libmsp_autograd.a \
         lib/libmsp_nn.a lib/libmsp_envs.a lib/libmsp_selfplay.a lib/libmsp_experiments.a lib/libmsp_reports.a \
         lib/libmsp_io.a lib/pkgconfig/msp-experiments.pc include/msp/experiments/run_log.h \
         lib/libmsp_sparse_solve.a lib/pkgconfig/msp-sparse-solve.pc \
         include/msp/reports/report.h; do
  [ -e "$prefix/$f" ] || fail "cmake --install did not install $f"
done
# The docs and examples beside the installed README (Note [installed docs],
# cmake/install.cmake): every docs/ and examples/ path it names is there, and
# every example's project.
docdir="$prefix/share/doc/msp"
readme_paths="$(grep -o '\(docs\|examples\)/[A-Za-z0-9_./-]*' "$docdir/README.md" | sed 's/\.*$//' | sort -u)"
[ -n "$readme_paths" ] || fail "the installed README names no docs/ or examples/ path"
for p in $readme_paths; do
  [ -e "$docdir/$p" ] || fail "the installed README names $p, which share/doc/msp does not have"
done
for dir in "$root"/examples/*/; do
  [ -f "$docdir/examples/$(basename "$dir")/CMakeLists.txt" ] || fail "share/doc/msp/examples/$(basename "$dir") is missing"
done
echo "share/doc/msp: the README's $(wc -w <<<"$readme_paths") docs/ and examples/ paths and every example: ok"
[ "$("$prefix/bin/msp" --version)" = "msp $(sed -n 's/^CMAKE_PROJECT_VERSION:STATIC=//p' "$build/CMakeCache.txt")" ] \
  || fail "msp --version says '$("$prefix/bin/msp" --version)', not the project's version"
"$prefix/bin/msp" --version
build_examples prefix "$prefix"
check_python prefix "$prefix/$python_dir/msp" "$prefix/$python_dir"

# The README's program and CMakeLists.txt ("Using msp as a library"), verbatim.
readme="$work/readme"
mkdir -p "$readme"
awk '/^## Using msp as a library/{on=1} on&&/^```cpp$/{c=1;next} c&&/^```$/{exit} c' "$root/README.md" >"$readme/fit.cpp"
awk '/^## Using msp as a library/{on=1} on&&/^```cmake$/{c=1;next} c&&/^```$/{exit} c' "$root/README.md" >"$readme/CMakeLists.txt"
[ -s "$readme/fit.cpp" ] && [ -s "$readme/CMakeLists.txt" ] || fail "README.md has no program under 'Using msp as a library'"
cmake -S "$readme" -B "$readme/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" >"$readme.log" 2>&1 \
  && cmake --build "$readme/build" >>"$readme.log" 2>&1 || { cat "$readme.log"; fail "the README's program does not build"; }
fit_out="$("$readme/build/fit")"
echo "README program: $fit_out"
[ "$fit_out" = "W 2.0000  b 1.0000" ] || fail "the README's program printed '$fit_out', not 'W 2.0000  b 1.0000'"

# The package itself: components bring exactly their dependencies, the CLI's
# are never searched for, the version and an unknown component are checked.
probe="$work/probe"
mkdir -p "$probe"
cat >"$probe/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.25)
project(probe LANGUAGES CXX)
find_package(msp 0.2 REQUIRED COMPONENTS autograd)
foreach(t msp::autograd)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "${t} is missing")
  endif()
endforeach()
foreach(t msp::nn msp::envs msp::selfplay msp::sparse_solve)
  if(TARGET ${t})
    message(FATAL_ERROR "COMPONENTS autograd also defined ${t}")
  endif()
endforeach()
get_target_property(_links msp::autograd INTERFACE_LINK_LIBRARIES)
if(_links MATCHES "SuiteSparse|cholmod|umfpack")
  message(FATAL_ERROR "msp::autograd links SuiteSparse (${_links}); only msp::sparse_solve may")
endif()
find_package(msp 0.2 REQUIRED COMPONENTS sparse_solve)
if(NOT TARGET msp::sparse_solve OR NOT TARGET SuiteSparse::CHOLMOD)
  message(FATAL_ERROR "COMPONENTS sparse_solve did not bring msp::sparse_solve and SuiteSparse")
endif()
get_target_property(_features msp::autograd INTERFACE_COMPILE_FEATURES)
if(NOT "cxx_std_20" IN_LIST _features)
  message(FATAL_ERROR "msp::autograd does not require cxx_std_20 of its users: ${_features}")
endif()
find_package(msp 0.2 REQUIRED COMPONENTS selfplay)
foreach(t msp::nn msp::envs msp::selfplay)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "COMPONENTS selfplay did not bring ${t}")
  endif()
endforeach()
foreach(p CLI11 fmt tomlplusplus)
  if(${p}_DIR OR ${p}_FOUND)
    message(FATAL_ERROR "find_package(msp) looked for ${p}, a dependency of the command line only")
  endif()
endforeach()
find_package(msp 0.3 QUIET COMPONENTS autograd)
if(msp_FOUND)
  message(FATAL_ERROR "msp 0.2 accepted a request for 0.3")
endif()
find_package(msp 0.1 QUIET COMPONENTS autograd)
if(msp_FOUND)
  message(FATAL_ERROR "msp 0.2 accepted a request for 0.1 (0.x: a minor version may break the API)")
endif()
find_package(msp 0.2 REQUIRED COMPONENTS reports)
foreach(t msp::experiments msp::reports msp::io)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "COMPONENTS reports did not bring ${t}")
  endif()
endforeach()
find_package(msp 0.2 QUIET COMPONENTS autograd nosuchthing)
if(msp_FOUND)
  message(FATAL_ERROR "an unknown component was accepted")
endif()
EOF
cmake -S "$probe" -B "$probe/build" -DCMAKE_PREFIX_PATH="$prefix" >"$probe.log" 2>&1 \
  || { cat "$probe.log"; fail "the CMake package's components or checks"; }
echo "package probe: components, cxx_std_20, autograd without SuiteSparse, sparse_solve with it, versions 0.1 and 0.3 refused, reports brings experiments, unknown component refused: ok"

echo "== 2. a program built with pkg-config"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
pkg-config --exists --print-errors "msp >= 0.2" "msp-autograd = $(pkg-config --modversion msp)" \
  "msp-reports = $(pkg-config --modversion msp)"
# shellcheck disable=SC2046  # word splitting of the flags is intended
c++ -std=c++20 -O2 $(pkg-config --cflags msp-autograd) "$root/examples/custom_op_gradcheck/main.cpp" \
    -o "$work/pc_custom_op" $(pkg-config --libs msp-autograd)
"$work/pc_custom_op"
# shellcheck disable=SC2046
c++ -std=c++20 -O2 $(pkg-config --cflags msp) "$root/examples/mlp_fit/main.cpp" -o "$work/pc_mlp_fit" \
    $(pkg-config --libs msp)
"$work/pc_mlp_fit"
# shellcheck disable=SC2046
c++ -std=c++20 -O2 $(pkg-config --cflags msp) "$root/examples/regularized_classifier/main.cpp" \
    -o "$work/pc_regularized_classifier" $(pkg-config --libs msp)
"$work/pc_regularized_classifier" 3
# Note [sparse solve component]: a dense model links no SuiteSparse library, through pkg-config or
# CMake; the sparse solve's own component brings it.
for exe in "$work/pc_mlp_fit" "$work/prefix/mlp_fit/mlp_fit"; do
  [ -x "$exe" ] || fail "no $exe to inspect"
  if readelf -d "$exe" | grep -Eiq 'cholmod|umfpack|suitesparse'; then
    fail "$exe, a dense MLP, links SuiteSparse: $(readelf -d "$exe" | grep -Ei 'cholmod|umfpack|suitesparse' | tr -s ' ')"
  fi
done
pkg-config --libs msp-sparse-solve | grep -q -- -lcholmod || fail "msp-sparse-solve.pc does not link CHOLMOD"
echo "a dense MLP (pkg-config and CMake) links no SuiteSparse library; msp-sparse-solve does: ok"
# the experiments and reports components: toml++, fmt, nlohmann-json and zstd come through Requires
# shellcheck disable=SC2046
c++ -std=c++20 -O2 $(pkg-config --cflags msp-reports) "$root/examples/read_run/main.cpp" -o "$work/pc_read_run" \
    $(pkg-config --libs msp-reports)
"$work/pc_read_run"
# The other examples too, with pkg-config's flags alone (no -std= of ours: the .pc files carry it).
for ex in "spiral_classifier msp-nn" "lstm_sequence msp-nn" "sparse_solve_fit msp-nn msp-sparse-solve"; do
  read -r name pcs <<<"$ex"
  # shellcheck disable=SC2046,SC2086
  c++ -O2 $(pkg-config --cflags $pcs) "$root/examples/$name/main.cpp" -o "$work/pc_$name" $(pkg-config --libs $pcs) \
    || fail "examples/$name does not build with pkg-config alone ($pcs)"
  "$work/pc_$name" >"$work/pc_$name.log" || { cat "$work/pc_$name.log"; fail "examples/$name (pkg-config) failed its check"; }
done
echo "every example builds and passes with pkg-config alone: ok"
# C++20 stated by the package (Note [stop at the C++ standard], autograd/cxx20.h):
# pkg-config's flags alone compile a consumer; -std=c++17 after them stops at msp's #error.
cxx20_src="$root/test/tools/cxx20_consumer.cpp"
pc_nn_flags="$(pkg-config --cflags msp-nn)"
case " $pc_nn_flags " in *" -std=c++20 "*) ;; *) fail "pkg-config --cflags msp-nn has no -std=c++20: $pc_nn_flags" ;; esac
# shellcheck disable=SC2086  # word splitting of the flags is intended
c++ -fsyntax-only $pc_nn_flags "$cxx20_src" || fail "pkg-config's flags alone do not compile $cxx20_src"
# shellcheck disable=SC2086
if c++ -fsyntax-only $pc_nn_flags -std=c++17 "$cxx20_src" 2>"$work/cxx17.log"; then fail "-std=c++17 compiled $cxx20_src"; fi
grep -m1 'error:' "$work/cxx17.log" | grep -q 'msp needs C++20: compile with -std=c++20' \
  || { cat "$work/cxx17.log"; fail "-std=c++17: the first error is not msp's #error"; }
echo "pkg-config: -std=c++20 in Cflags; a -std=c++17 consumer stops at 'msp needs C++20': ok"
unset PKG_CONFIG_PATH

echo "== 3. MSP_LIBRARIES_ONLY configures without the command line's dependencies"
cmake -S "$root" -B "$work/libonly" -DMSP_LIBRARIES_ONLY=ON \
      -DCMAKE_DISABLE_FIND_PACKAGE_CLI11=ON -DCMAKE_DISABLE_FIND_PACKAGE_fmt=ON \
      -DCMAKE_DISABLE_FIND_PACKAGE_tomlplusplus=ON -DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON \
      -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON >"$work/libonly.log" 2>&1 \
  || { cat "$work/libonly.log"; fail "MSP_LIBRARIES_ONLY=ON needs a dependency of the command line or the tests"; }
targets="$(cmake --build "$work/libonly" --target help)"
for t in msp_autograd msp_nn msp_envs msp_selfplay; do
  grep -q "\.\.\. $t\$" <<<"$targets" || fail "MSP_LIBRARIES_ONLY=ON has no target $t"
done
if grep -q '\.\.\. msp$' <<<"$targets"; then fail "MSP_LIBRARIES_ONLY=ON still builds the msp command line"; fi
echo "libraries-only configure: 4 library targets, no msp, no CLI11/fmt/toml++/GTest/benchmark: ok"

echo "== 4. cpack -G DEB; the library package alone, then all; the examples against /usr; dpkg -r"
if [ "$(id -u)" -ne 0 ]; then
  sudo -n true 2>/dev/null || fail "dpkg -i needs root or passwordless sudo"
  sudo_cmd=(sudo -n)
fi
# Note [deb split] (cmake/install.cmake): one package per install component.
for p in "${deb_packages[@]}"; do
  if dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "installed"; then
    fail "a package named $p is already installed; remove it first (dpkg -r $p)"
  fi
done
cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/deb" >"$work/cpack.log" 2>&1 \
  || { cat "$work/cpack.log"; fail "cpack -G DEB"; }
debs=()
: >"$work/deb-files.txt"
for p in "${deb_packages[@]}"; do
  f="$(ls "$work"/deb/"${p}"_*.deb 2>/dev/null || true)"
  if [ -z "$f" ]; then
    [ "$p" = python3-msp ] && [ -z "$python_exe" ] && continue
    fail "cpack made no $p package"
  fi
  debs+=("$f")
  dpkg-deb --field "$f" Package Version Depends
  # Every regular file and symlink of the package, as an absolute path.
  dpkg-deb --fsys-tarfile "$f" | tar -t | sed -n 's|^\./|/|p' | grep -v '/$' >"$work/deb-files-$p.txt"
  cat "$work/deb-files-$p.txt" >>"$work/deb-files.txt"
  echo "$(wc -l <"$work/deb-files-$p.txt") files in $(basename "$f")"
done
# A library user installs neither the command line nor its dependencies.
if dpkg-deb --field "${debs[0]}" Depends | grep -Eq 'fmt|toml'; then
  fail "libmsp-dev depends on the command line's fmt or toml++: $(dpkg-deb --field "${debs[0]}" Depends)"
fi
if grep -q '^/usr/bin/' "$work/deb-files-libmsp-dev.txt"; then fail "libmsp-dev ships a program"; fi
"${sudo_cmd[@]}" dpkg -i "${debs[0]}" >"$work/dpkg-i.log" 2>&1 || { cat "$work/dpkg-i.log"; fail "dpkg -i libmsp-dev"; }
deb_installed=1
[ -e /usr/bin/msp ] && fail "/usr/bin/msp exists with libmsp-dev alone"
lib_only="$work/deb-lib-only"
( cmake -S "$root/examples/mlp_fit" -B "$lib_only" -DCMAKE_BUILD_TYPE=Release && cmake --build "$lib_only" ) \
  >"$lib_only.log" 2>&1 || { cat "$lib_only.log"; fail "examples/mlp_fit does not build against libmsp-dev alone"; }
"$lib_only/mlp_fit" || fail "examples/mlp_fit failed its own check (libmsp-dev alone)"
echo "libmsp-dev alone: no msp binary, no fmt or toml++, examples/mlp_fit builds and runs: ok"
"${sudo_cmd[@]}" dpkg -i "${debs[@]}" >>"$work/dpkg-i.log" 2>&1 || { cat "$work/dpkg-i.log"; fail "dpkg -i"; }
[ "$(command -v msp)" = /usr/bin/msp ] || fail "msp is not /usr/bin/msp after dpkg -i"
/usr/bin/msp --version
pkg-config --exists --print-errors msp
build_examples deb ""
check_python deb "/usr/$python_dir/msp"
installed=()
for p in "${deb_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "installed" && installed+=("$p")
done
"${sudo_cmd[@]}" dpkg -r "${installed[@]}" >"$work/dpkg-r.log" 2>&1 || { cat "$work/dpkg-r.log"; fail "dpkg -r"; }
deb_installed=0
for p in "${deb_packages[@]}"; do
  if dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "installed"; then fail "$p still installed after dpkg -r"; fi
done
left=0
while read -r f; do
  if [ -e "$f" ] || [ -L "$f" ]; then echo "left behind: $f" >&2; left=1; fi
done <"$work/deb-files.txt"
for d in /usr/include/msp /usr/lib/cmake/msp /usr/share/doc/msp; do
  if [ -e "$d" ]; then echo "left behind: $d" >&2; left=1; fi
done
[ "$left" = 0 ] || fail "dpkg -r left files behind"
echo "dpkg -r: no file of the packages remains"
echo "check-install: ok"

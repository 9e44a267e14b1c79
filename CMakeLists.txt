cmake_minimum_required(VERSION 3.25)
project(msp VERSION 0.2.0 LANGUAGES CXX)

# Note [floating point]: environments must stay bit-exact with their Python
# originals (docs/environments.md, "Classic control: floating-point rules"),
# so FMA contraction is off
# and fast-math is never used, in every build type.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MSP_WERROR "Treat warnings as errors" OFF)
option(MSP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MSP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MSP_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(MSP_FUZZ "Build the libFuzzer targets of test/fuzz (clang only; implies ASan + UBSan)" OFF)
option(MSP_TSAN "Build with ThreadSanitizer" OFF)
option(MSP_UNITY "Unity (jumbo) build: merge each target's sources, for faster one-off builds such as CI's sanitizer builds" OFF)
option(MSP_PYTHON "Build the Python module msp (python/, docs/python.md) when python3-dev and pybind11 are found" ON)
option(MSP_LIBRARIES_ONLY "Build and install the four libraries alone: no command line, tests or benchmarks, so CLI11, fmt, toml++, GoogleTest and Google Benchmark are not needed" OFF)
if(MSP_LIBRARIES_ONLY)
  set(MSP_BUILD_TESTS OFF)
  set(MSP_BUILD_BENCH OFF)
  if(MSP_FUZZ)
    message(FATAL_ERROR "MSP_FUZZ needs the command line's loaders; it cannot be combined with MSP_LIBRARIES_ONLY")
  endif()
endif()

add_compile_options(-Wall -Wextra -ffp-contract=off)

# Note [no semantic interposition]: with the Python module the layers are
# compiled position-independent (python/CMakeLists.txt), and GCC then assumes
# that any function a library exports may be replaced when it is loaded (ELF
# symbol interposition), so it stops inlining a layer's functions into each
# other: Rng::next_u32 into Rng::random, and so on, also in the msp binary,
# which links the same archives. Nothing here is meant to be interposed, so
# the build says so. It changes no floating-point result: inlining reorders
# no operation, and -ffp-contract=off still holds (the reference logs and the
# golden traces are unchanged). docs/performance.md, "Position-independent
# code", has the measurement.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-fno-semantic-interposition)
endif()

# Note [no fused multiply-add]: -ffp-contract=off stops the compiler from
# fusing a * b + c, but not Eigen: with FMA in the target (-mfma,
# -march=native, -march=x86-64-v3 and up) Eigen's packet math calls fused
# multiply-add intrinsics, and every trained run drifts from the committed
# ones within a few thousand episodes (found by issue 28's bisect: the
# 10-seed MazeBase grid of 2026-12-17 was made by such a build, and the
# project's build does not reproduce it). So a build whose flags enable FMA
# stops here, unless MSP_ALLOW_FMA says its runs need not match.
option(MSP_ALLOW_FMA "Allow compiler flags that enable FMA (runs then differ from the committed results)" OFF)
include(CheckCXXSourceCompiles)
unset(MSP_TARGET_WITHOUT_FMA CACHE)
check_cxx_source_compiles("#ifdef __FMA__\n#error FMA\n#endif\nint main() { return 0; }" MSP_TARGET_WITHOUT_FMA)
if(NOT MSP_TARGET_WITHOUT_FMA AND NOT MSP_ALLOW_FMA)
  message(FATAL_ERROR
    "The compiler flags (CMAKE_CXX_FLAGS='${CMAKE_CXX_FLAGS}') enable fused multiply-add: Eigen would use it, and "
    "trained runs would no longer match the committed results or another machine's (Note [no fused multiply-add] "
    "in CMakeLists.txt). Drop -march/-mfma, or configure with -DMSP_ALLOW_FMA=ON to accept that.")
endif()
# GCC 12 reports -Wrestrict false positives inside libstdc++ for ordinary
# std::string concatenation at -O2 (GCC bug 105651, fixed in GCC 13).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(MSP_WERROR)
  add_compile_options(-Werror)
endif()
if(MSP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MSP_TSAN)
  if(MSP_SANITIZE OR MSP_FUZZ)
    message(FATAL_ERROR "MSP_TSAN cannot be combined with MSP_SANITIZE or MSP_FUZZ")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# Note [fuzzing]: every object gets the fuzzer's coverage instrumentation
# (fuzzer-no-link) and both sanitizers; only the fuzz targets link libFuzzer's
# main (test/fuzz/CMakeLists.txt). scripts/fuzz.sh is the way to run them.
if(MSP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MSP_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++); this is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Line tables are what a sanitizer report needs (OSS-Fuzz builds the same
  # way); full -g would only slow the fuzz build.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

# Note [unity build]: MSP_UNITY compiles each target as a few merged
# translation units, so Eigen and GoogleTest headers are parsed once per batch
# instead of once per file. File-local names must therefore be unique within a
# target; a file that must stand alone is marked SKIP_UNITY_BUILD_INCLUSION
# beside its target, with the reason.
if(MSP_UNITY)
  set(CMAKE_UNITY_BUILD ON)
  # 16 puts each library and test binary in one or two units, which still
  # keeps two cores busy; in the ASan build it took ~8% less CPU and wall time
  # than 8.
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
  # GCC skips -Wsubobject-linkage only in the main file, so in a unity source
  # it flags anonymous-namespace types in every merged .cpp as if they were in
  # a header. The normal build still checks the real headers.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-subobject-linkage)
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SuiteSparse REQUIRED COMPONENTS CHOLMOD UMFPACK)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(zstd 1.5 REQUIRED)  # Debian: libzstd-dev (its CMake package)
if(NOT MSP_LIBRARIES_ONLY)  # the command line's own dependencies
  find_package(CLI11 REQUIRED)
  find_package(fmt REQUIRED)
  find_package(tomlplusplus 3 REQUIRED)
endif()
include(GNUInstallDirs)

# msp_layer(NAME DEPS... [EXCLUDE FILE...]): one library target per layer
# folder, sources globbed from that folder (CONFIGURE_DEPENDS re-globs when
# files appear) but for the EXCLUDEd ones (a component of their own, e.g.
# autograd's sparse solve).
# Each layer is also an installed component of the exported package
# (cmake/mspConfig.cmake.in): target msp_NAME, exported as msp::NAME, with its
# headers under include/msp/NAME/.
function(msp_layer name)
  cmake_parse_arguments(PARSE_ARGV 1 _layer "" "" "EXCLUDE")
  set(_deps ${_layer_UNPARSED_ARGUMENTS})
  file(GLOB _src CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp"
       "${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp")
  foreach(_x IN LISTS _layer_EXCLUDE)
    list(REMOVE_ITEM _src "${CMAKE_CURRENT_SOURCE_DIR}/${_x}")
  endforeach()
  set(_inc "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>" "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/msp>")
  if(_src)
    add_library(msp_${name} STATIC ${_src})
    target_include_directories(msp_${name} PUBLIC ${_inc})
    target_link_libraries(msp_${name} PUBLIC ${_deps})
    target_compile_features(msp_${name} PUBLIC cxx_std_20)
  else()  # a layer with headers only (or none yet)
    add_library(msp_${name} INTERFACE)
    target_include_directories(msp_${name} INTERFACE ${_inc})
    target_link_libraries(msp_${name} INTERFACE ${_deps})
    target_compile_features(msp_${name} INTERFACE cxx_std_20)
  endif()
  set_target_properties(msp_${name} PROPERTIES EXPORT_NAME ${name})
  add_library(msp::${name} ALIAS msp_${name})
  # Note [deb split] (cmake/install.cmake): the libraries that need the
  # command line's fmt and toml++ go in a package of their own.
  if(name STREQUAL "experiments" OR name STREQUAL "reports")
    set(_comp experiments)
  else()
    set(_comp dev)
  endif()
  # (COMPONENT belongs to each kind of artefact: ARCHIVE and LIBRARY each name it.)
  install(TARGETS msp_${name} EXPORT msp-${name}-targets ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
          COMPONENT ${_comp} LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT ${_comp})
  install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/msp/${name}"
          COMPONENT ${_comp} FILES_MATCHING PATTERN "*.h")
  install(EXPORT msp-${name}-targets NAMESPACE msp:: DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/msp"
          COMPONENT ${_comp})
endfunction()

# Layers: io <- nn; autograd <- nn <- selfplay -> envs; selfplay, io <- experiments <- reports <- bin.
add_subdirectory(io)
add_subdirectory(autograd)
add_subdirectory(nn)
add_subdirectory(envs)
add_subdirectory(selfplay)
if(NOT MSP_LIBRARIES_ONLY)
  add_subdirectory(experiments)
  add_subdirectory(reports)
  add_subdirectory(bin)
endif()
if(MSP_PYTHON)
  # the `msp` Python module over envs/ and, when built, experiments/ and reports/ (docs/python.md)
  add_subdirectory(python)
endif()

if(MSP_FUZZ)
  enable_testing()  # the fuzz replay tests (Note [fuzz replay tests], test/fuzz/CMakeLists.txt)
  add_subdirectory(test/fuzz)
endif()

if(MSP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(test)
endif()

# The installed package: find_package(msp), pkg-config and `cpack -G DEB`
# (cmake/install.cmake).
include(cmake/install.cmake)

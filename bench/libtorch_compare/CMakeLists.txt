# The LibTorch comparison (docs/performance.md, "Against LibTorch 1.13"): the
# same three training steps through msp's installed package and through
# Debian's LibTorch 1.13. A project of its own, not part of msp's build:
# LibTorch is no dependency of msp. run.sh installs an msp build into a
# temporary prefix, configures this project against it and runs compare.py:
#   bench/libtorch_compare/run.sh [MSP_BUILD_DIR] [--rounds N]
# By hand:
#   cmake --install build --prefix PREFIX
#   cmake -S bench/libtorch_compare -B OUT -DCMAKE_PREFIX_PATH=PREFIX && cmake --build OUT
# Debian's libtorch-dev (scripts/install-anchor-deps.sh) puts TorchConfig.cmake
# in /usr/lib/x86_64-linux-gnu/cmake/Torch, on CMake's default search path.
cmake_minimum_required(VERSION 3.25)
project(msp_libtorch_compare LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# msp_step as msp's user builds it: no C++ standard set here, msp::nn carries
# cxx_std_20.
find_package(msp 0.2 REQUIRED COMPONENTS nn)
add_executable(msp_step msp_step.cpp workload.h)
target_link_libraries(msp_step PRIVATE msp::nn)
target_compile_options(msp_step PRIVATE -Wall -Wextra -ffp-contract=off)

# torch_step as bench/anchors builds LibTorch programs: C++17, TORCH_CXX_FLAGS.
find_package(Torch REQUIRED)
add_executable(torch_step torch_step.cpp workload.h)
set_target_properties(torch_step PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(torch_step PRIVATE ${TORCH_LIBRARIES})
# -ffp-contract=off as msp's own build; no -ffast-math.
target_compile_options(torch_step PRIVATE ${TORCH_CXX_FLAGS} -Wall -Wextra -ffp-contract=off)

# The LibTorch speed anchor (docs/performance.md, "The anchors"). A project of
# its own, not part of msp's build: LibTorch is no dependency of msp.
#   cmake -S bench/anchors -B BUILD -DCMAKE_BUILD_TYPE=Release && cmake --build BUILD
# scripts/bench-side-by-side.sh does this; scripts/install-anchor-deps.sh
# installs Debian's libtorch-dev, whose TorchConfig.cmake lies in
# /usr/lib/x86_64-linux-gnu/cmake/Torch, on CMake's default search path.
cmake_minimum_required(VERSION 3.18)
project(msp_anchors LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Torch REQUIRED)

add_executable(libtorch_anchor libtorch_anchor.cpp)
target_link_libraries(libtorch_anchor PRIVATE ${TORCH_LIBRARIES})
# -ffp-contract=off as msp's own build; no -ffast-math.
target_compile_options(libtorch_anchor PRIVATE ${TORCH_CXX_FLAGS} -Wall -Wextra -ffp-contract=off)

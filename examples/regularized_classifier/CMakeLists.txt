# An outside project that uses msp through its installed CMake package only.
cmake_minimum_required(VERSION 3.25)
project(msp_example_regularized_classifier LANGUAGES CXX)

find_package(msp 0.2 REQUIRED COMPONENTS nn)

add_executable(regularized_classifier main.cpp)
# msp::nn brings its headers, its dependencies and C++20.
target_link_libraries(regularized_classifier PRIVATE msp::nn)

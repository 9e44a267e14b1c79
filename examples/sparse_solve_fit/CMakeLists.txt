# An outside project that uses msp through its installed CMake package only.
cmake_minimum_required(VERSION 3.25)
project(msp_example_sparse_solve_fit LANGUAGES CXX)

find_package(msp 0.2 REQUIRED COMPONENTS nn sparse_solve)

add_executable(sparse_solve_fit main.cpp)
# msp::nn brings its headers, its dependencies and C++20; msp::sparse_solve
# the sparse solve and SuiteSparse, which nothing else needs.
target_link_libraries(sparse_solve_fit PRIVATE msp::nn msp::sparse_solve)

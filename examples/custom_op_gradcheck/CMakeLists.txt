# An outside project that uses msp through its installed CMake package only.
cmake_minimum_required(VERSION 3.25)
project(msp_example_custom_op_gradcheck LANGUAGES CXX)

find_package(msp 0.2 REQUIRED COMPONENTS autograd)

add_executable(custom_op_gradcheck main.cpp)
# msp::autograd brings its headers, its dependencies and C++20.
target_link_libraries(custom_op_gradcheck PRIVATE msp::autograd)

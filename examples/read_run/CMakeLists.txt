# An outside project that runs an experiment, writes its report and reads a
# run folder back through msp's installed experiments and reports components.
cmake_minimum_required(VERSION 3.25)
project(msp_example_read_run LANGUAGES CXX)

find_package(msp 0.2 REQUIRED COMPONENTS reports)

add_executable(read_run main.cpp)
# msp::reports brings msp::experiments, msp::selfplay and the layers below,
# toml++, fmt and C++20.
target_link_libraries(read_run PRIVATE msp::reports)

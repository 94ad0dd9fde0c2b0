# A program outside the tree, built against the installed package (tests/package_test.sh).
cmake_minimum_required(VERSION 3.20)
project(semfuse_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(semfuse 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE semfuse::fusion semfuse::io semfuse::mesh semfuse::nn)

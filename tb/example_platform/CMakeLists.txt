# An out-of-tree SystemC platform that uses ptp as an installed package (docs/package.md):
#   cmake -S tb/example_platform -B ex -DCMAKE_PREFIX_PATH=PREFIX && cmake --build ex
# tests/package_test.cmake installs ptp into a temporary prefix and builds and runs this.
cmake_minimum_required(VERSION 3.20)
project(ptp_example_platform LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(ptp 0.1 CONFIG REQUIRED)

add_executable(example_platform main.cpp)
target_link_libraries(example_platform PRIVATE ptp::ip ptp::host)

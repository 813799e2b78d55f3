cmake_minimum_required(VERSION 3.20)
project(ptp VERSION 0.1.0 LANGUAGES CXX)

# Debian's libsystemc is built as C++17; any other standard fails to link.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(PTP_NATIVE "Tune for the build machine (-march=native)" OFF)
option(PTP_TESTS "Build the Catch2 test suite" ON)
option(PTP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PTP_FUZZ "Build the libFuzzer targets (needs clang; scripts/fuzz.sh)" OFF)
if(PTP_NATIVE)
  add_compile_options(-march=native)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(PTP_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PTP_SANITIZE)
  # Every UB report is an error (no recovery), so a finding fails its test. (PTP_SANITIZE_FLAGS: the
  # package test builds the out-of-tree example with them, to link the instrumented install.)
  set(PTP_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_compile_options(${PTP_SANITIZE_FLAGS} -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(OpenSSL REQUIRED)   # SHA-256 of frame buffers (fb_sha256)

# SystemC: Debian ships pkg-config files only.
find_package(SystemCLanguage CONFIG QUIET)
if(SystemCLanguage_FOUND)
  add_library(ptp_systemc INTERFACE)
  target_link_libraries(ptp_systemc INTERFACE SystemC::systemc)
else()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(SYSTEMC REQUIRED IMPORTED_TARGET systemc)
  add_library(ptp_systemc INTERFACE)
  target_link_libraries(ptp_systemc INTERFACE PkgConfig::SYSTEMC)
endif()
set(PTP_SYSTEMC_CONFIG ${SystemCLanguage_FOUND})  # how ptpConfig.cmake finds SystemC again

# Headers are included by their path from the repository root ("hw/datapath/datapath.hpp"); the
# installed package keeps the same paths under include/ptp (docs/package.md).
include(GNUInstallDirs)
set(PTP_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/ptp)
set(PTP_INCLUDE_INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${PTP_INSTALL_INCLUDEDIR}>)

add_subdirectory(hw)
add_subdirectory(host)
add_subdirectory(models)
add_subdirectory(tb)

# The CMake package: find_package(ptp CONFIG) gives ptp::datapath, ptp::hw, ptp::models, ptp::bus,
# ptp::cycle, ptp::host, ptp::ip (docs/package.md; tests/package_test.cmake builds
# tb/example_platform against an installed copy).
include(scripts/cmake/ptp_package.cmake)

if(PTP_TESTS)
  find_package(Catch2 2 REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()

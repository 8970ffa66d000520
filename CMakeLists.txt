cmake_minimum_required(VERSION 3.22)
project(ssme_benchmark VERSION 0.1.0 LANGUAGES CXX)

# Reference implementation of the FlowFace screen space motion error (SSME) benchmark.
# Data flows one way: io -> adapters -> metrics -> benchmark -> reports (see README.md).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ProjectOptions)
include(Dependencies)

option(SSME_BUILD_TESTS "Build the Catch2 test suite" ON)
option(SSME_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
# The bench_* performance programs print figures; no test runs them, so the sanitizer build skips
# them.
option(SSME_BUILD_BENCH_PROGRAMS "Build the bench_* performance programs" ON)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(adapters)
add_subdirectory(metrics)
add_subdirectory(reports)
add_subdirectory(benchmark)
add_subdirectory(synthetic)
add_subdirectory(regions)

if(SSME_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

if(SSME_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

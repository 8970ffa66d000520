cmake_minimum_required(VERSION 3.22)
project(ssme_benchmark VERSION 0.1.0 LANGUAGES CXX)

# Reference implementation of the FlowFace screen space motion error (SSME) benchmark.
# Data flows one way: io -> adapters -> metrics -> benchmark -> reports, with the programs in exe/,
# perf/ and the Python package in python/ above the libraries (README.md, "Layout";
# tests/repo/check_layers.py enforces it).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ProjectOptions)
include(Dependencies)

option(SSME_BUILD_TESTS "Build the Catch2 test suite" ON)
option(SSME_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
# The bench_* performance programs print figures; no test runs them, so the sanitizer build skips
# them.
option(SSME_BUILD_BENCH_PROGRAMS "Build the bench_* performance programs" ON)
# The Python package (python/, docs/python.md; needs pybind11 and the Python headers). The release
# preset turns it on; the sanitizer and fuzz presets leave it off.
option(SSME_BUILD_PYTHON "Build the Python package ssme (pybind11)" OFF)
if(EXISTS /usr/bin/python3)
  set(ssme_default_python /usr/bin/python3)
else()
  find_program(ssme_default_python python3)
endif()
# Debian's interpreter by default, where python3-numpy lives (PATH may list another first).
set(SSME_PYTHON_EXECUTABLE "${ssme_default_python}" CACHE FILEPATH
    "Python interpreter of the Python package and its tests")
if(SSME_BUILD_PYTHON)
  # The libraries are linked into the extension module, a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# Libraries, lowest layer first.
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(regions)
add_subdirectory(adapters)
add_subdirectory(metrics)
add_subdirectory(benchmark)
add_subdirectory(reports)
add_subdirectory(synthetic)
# Programs.
add_subdirectory(exe)
if(SSME_BUILD_BENCH_PROGRAMS)
  add_subdirectory(perf)
endif()

install(FILES README.md docs/protocol.md docs/adapters.md docs/cli.md docs/reliability.md
              docs/python.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ssme/schemas OPTIONAL)

if(SSME_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

if(SSME_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# After enable_testing(): python/ registers its pytest suite with ctest.
if(SSME_BUILD_PYTHON)
  add_subdirectory(python)
endif()

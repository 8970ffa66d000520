# Warnings and sanitizers as an interface target every project target links.
# No -march=native: results and binaries must be portable (Embree dispatches SIMD at run time).
add_library(ssme_warnings INTERFACE)
target_compile_options(ssme_warnings INTERFACE -Wall -Wextra)
# GCC 12's -Wrestrict misfires inside libstdc++'s std::string concatenation at -O3 (GCC bug
# 105329), not in our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(ssme_warnings INTERFACE -Wno-restrict)
endif()
add_library(ssme_options INTERFACE)
target_link_libraries(ssme_options INTERFACE ssme_warnings)
# The sources of the Catch2 tests (tests/CMakeLists.txt) link this one instead.
add_library(ssme_test_options INTERFACE)
target_link_libraries(ssme_test_options INTERFACE ssme_warnings)

set(SSME_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined")
if(SSME_SANITIZE)
  target_compile_options(ssme_options INTERFACE -fsanitize=${SSME_SANITIZE} -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined)
  target_link_options(ssme_options INTERFACE -fsanitize=${SSME_SANITIZE})
  # The tests' own sources get every sanitizer but UBSan; the libraries and programs they call
  # keep all. UBSan's checks of every dereference in Catch2's expanded assertions made a test
  # file's instrumented compile 37 s instead of 23 s (adapters/prediction_test.cc), and the tests'
  # files were 492 s of the sanitizer build's 881 s.
  string(REPLACE "," ";" ssme_test_sanitize "${SSME_SANITIZE}")
  list(REMOVE_ITEM ssme_test_sanitize undefined)
  list(JOIN ssme_test_sanitize "," ssme_test_sanitize)
  if(ssme_test_sanitize)
    target_compile_options(ssme_test_options INTERFACE -fsanitize=${ssme_test_sanitize}
                                                       -fno-omit-frame-pointer)
  endif()
  target_link_options(ssme_test_options INTERFACE -fsanitize=${SSME_SANITIZE})
endif()

# Adds a module library with the repository root as include root, so includes read
# "core/camera.h", "metrics/ssme.h" (COLMAP style).
function(ssme_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ssme_options ${ARG_PRIVATE_DEPS})
endfunction()

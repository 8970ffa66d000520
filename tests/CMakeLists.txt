# One Catch2 v2 executable per unit (tests/<module>/<unit>_test.cc, target <module>_<unit>_test),
# registered with ctest; each module folder lists its units and what they link.
# Catch2's main comes prebuilt with Debian's catch2 (libCatch2WithMain.a): compiling Catch2's
# implementation ourselves cost 25 s of CPU in release and 89 s under the sanitizers, per build.
add_library(ssme_test_main INTERFACE)
target_link_libraries(ssme_test_main INTERFACE Catch2::Catch2WithMain)
target_include_directories(ssme_test_main INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ssme_test_main INTERFACE SSME_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                    SSME_BINARY_DIR="${PROJECT_BINARY_DIR}")

# Every test program is built into <build>/tests and runs there: beside <build>/bin, so that it
# finds the shipped descriptors in <build>/share the way the programs do (regions/shipped.h).
set(SSME_TEST_BINARY_DIR ${PROJECT_BINARY_DIR}/tests)

function(ssme_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ssme_test_main ssme_test_options ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SSME_TEST_BINARY_DIR})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES WORKING_DIRECTORY ${SSME_TEST_BINARY_DIR})
  if(ARG_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()

# ctest -j starts the costliest tests first, by the timings of earlier runs; a clean clone (CI) has
# none, and would start the longest sanitizer tests last. Each folder gives its long tests a COST:
# their seconds (under ASan + UBSan where CI runs them there, else release) stand in until ctest
# has its own.

# ssme_add_unit_tests(<module> DEPS ... UNITS a b ...): <module>_<unit> from <unit>.cc.
function(ssme_add_unit_tests module)
  cmake_parse_arguments(ARG "" "" "DEPS;UNITS;LABELS" ${ARGN})
  foreach(unit ${ARG_UNITS})
    ssme_add_test(${module}_${unit} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${unit}.cc
                  DEPS ${ARG_DEPS} LABELS ${ARG_LABELS})
  endforeach()
endfunction()

foreach(module core io regions adapters metrics benchmark reports synthetic e2e reliability schemas
               repo)
  add_subdirectory(${module})
endforeach()

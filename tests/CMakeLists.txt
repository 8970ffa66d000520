# One Catch2 v2 executable per unit (tests/<module>/<unit>_test.cc), registered with ctest.
# A module's tests link that module's library; tests/<module>/extra.cmake may add more.
# Catch2's main comes prebuilt with Debian's catch2 (libCatch2WithMain.a): compiling Catch2's
# implementation ourselves cost 25 s of CPU in release and 89 s under the sanitizers, per build.
add_library(ssme_test_main INTERFACE)
target_link_libraries(ssme_test_main INTERFACE Catch2::Catch2WithMain)
target_include_directories(ssme_test_main INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ssme_test_main INTERFACE SSME_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                    SSME_BINARY_DIR="${PROJECT_BINARY_DIR}")

function(ssme_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ssme_test_main ssme_test_options ${ARG_DEPS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  if(ARG_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()

set(SSME_TEST_DEPS_core ssme_core)
set(SSME_TEST_DEPS_io ssme_io)
set(SSME_TEST_DEPS_regions ssme_regions)
set(SSME_TEST_DEPS_adapters ssme_adapters ssme_metrics)
set(SSME_TEST_DEPS_metrics ssme_metrics ssme_io)
set(SSME_TEST_DEPS_benchmark ssme_benchmark)
set(SSME_TEST_DEPS_reports ssme_reports)
set(SSME_TEST_DEPS_synthetic ssme_synthetic ssme_benchmark)
set(SSME_TEST_DEPS_e2e ssme_reports ssme_synthetic)
set(SSME_TEST_DEPS_reliability ssme_reports ssme_synthetic)

foreach(module core io regions adapters metrics benchmark reports synthetic e2e reliability)
  set(dir ${CMAKE_CURRENT_SOURCE_DIR}/${module})
  if(EXISTS ${dir}/extra.cmake)
    include(${dir}/extra.cmake)
  endif()
  file(GLOB unit_tests CONFIGURE_DEPENDS ${dir}/*_test.cc)
  foreach(source ${unit_tests})
    get_filename_component(unit ${source} NAME_WE)
    if(NOT TARGET ${module}_${unit})
      ssme_add_test(${module}_${unit} SOURCES ${source} DEPS ${SSME_TEST_DEPS_${module}})
    endif()
  endforeach()
endforeach()

# ctest -j starts the costliest tests first, by the timings of earlier runs; a clean clone (CI) has
# none, and started the longest sanitizer tests last. Their seconds (under ASan + UBSan where CI
# runs them there, else release; docs/reliability.md) stand in until ctest has its own.
set_tests_properties(synthetic_behaviour_test PROPERTIES COST 19)
set_tests_properties(reliability_bad_inputs PROPERTIES COST 100)
set_tests_properties(synthetic_generator_test PROPERTIES COST 60)
set_tests_properties(e2e_cli_test PROPERTIES COST 48)
set_tests_properties(metrics_chamfer_test PROPERTIES COST 46)  # the SPEC 3 brute-force reference
set_tests_properties(reliability_determinism PROPERTIES COST 28)
set_tests_properties(reliability_limits_test PROPERTIES COST 20)
set_tests_properties(e2e_html_browser_test PROPERTIES COST 8)

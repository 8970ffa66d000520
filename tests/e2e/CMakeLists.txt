# End-to-end tests of ssme_eval. The synthetic "tiny" subset is generated once by a fixture test;
# the CLI test runs the real ssme_eval binary on it and on a hand-built plane tree.
set(SSME_E2E_DATA ${SSME_TEST_BINARY_DIR}/e2e/synth_tiny)
add_test(NAME e2e_generate_tiny
         COMMAND ${CMAKE_COMMAND} -E env $<TARGET_FILE:ssme_synth> --size tiny --out ${SSME_E2E_DATA})
set_tests_properties(e2e_generate_tiny PROPERTIES FIXTURES_SETUP e2e_tiny_data)

# cli_test: evaluation, shards, resume, prepare, compare of entries; cli_tools_test: check, init,
# selections, refused empty or unreadable inputs, the terminal table, leaderboard messages, run
# comparisons and exports. Each works in its own folder (cli_fixture.h).
foreach(unit cli_test cli_tools_test)
  ssme_add_test(e2e_${unit} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${unit}.cc
                DEPS ssme_reports ssme_synthetic opencv::imgcodecs)
  add_dependencies(e2e_${unit} ssme_eval ssme_synth)
  target_compile_definitions(e2e_${unit} PRIVATE SSME_EVAL_EXE="$<TARGET_FILE:ssme_eval>"
                                                 SSME_E2E_DATA="${SSME_E2E_DATA}"
                                                 SSME_E2E_WORK="e2e_${unit}_work")
  set_tests_properties(e2e_${unit} PROPERTIES FIXTURES_REQUIRED e2e_tiny_data TIMEOUT 1200)
endforeach()

# The HTML report in a real browser (headless Chromium): DOM content and a non-blank screenshot.
# Exit code 77 = skipped (no chromium installed); CI installs it (./run test).
ssme_add_test(e2e_html_browser_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/html_browser_test.cc
              DEPS ssme_reports opencv::core opencv::imgcodecs)
set_tests_properties(e2e_html_browser_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

add_test(NAME e2e_wait_policy
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/wait_policy.sh $<TARGET_FILE:ssme_eval>)
set_tests_properties(e2e_wait_policy PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(e2e_cli_test PROPERTIES COST 48)
set_tests_properties(e2e_html_browser_test PROPERTIES COST 8)

# The perf programs answer --help / -h with their usage instead of running (not built under the
# sanitizer presets).
if(TARGET bench_ssme AND TARGET bench_chamfer AND TARGET bench_readers AND TARGET bench_report)
  add_test(NAME e2e_perf_help
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/perf_help.sh $<TARGET_FILE:bench_ssme>
                   $<TARGET_FILE:bench_chamfer> $<TARGET_FILE:bench_readers>
                   $<TARGET_FILE:bench_report>)
  set_tests_properties(e2e_perf_help PROPERTIES TIMEOUT 300)
endif()

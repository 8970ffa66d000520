# End-to-end tests of ssme_eval (issue 7.5). The synthetic "tiny" subset is generated once by a
# fixture test; the CLI test runs the real ssme_eval binary on it and on a hand-built plane tree.
set(SSME_E2E_DATA ${CMAKE_CURRENT_BINARY_DIR}/e2e/synth_tiny)
add_test(NAME e2e_generate_tiny
         COMMAND ${CMAKE_COMMAND} -E env $<TARGET_FILE:ssme_synth> --size tiny --out ${SSME_E2E_DATA})
set_tests_properties(e2e_generate_tiny PROPERTIES FIXTURES_SETUP e2e_tiny_data)

ssme_add_test(e2e_cli_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/cli_test.cc
              DEPS ssme_reports ssme_synthetic opencv::imgcodecs)
add_dependencies(e2e_cli_test ssme_eval ssme_synth)
target_compile_definitions(e2e_cli_test PRIVATE SSME_EVAL_EXE="$<TARGET_FILE:ssme_eval>"
                                                SSME_E2E_DATA="${SSME_E2E_DATA}")
set_tests_properties(e2e_cli_test PROPERTIES FIXTURES_REQUIRED e2e_tiny_data TIMEOUT 1200)

# The HTML report in a real browser (headless Chromium): DOM content and a non-blank screenshot.
# Exit code 77 = skipped (no chromium installed); CI installs it (./run test).
ssme_add_test(e2e_html_browser_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/html_browser_test.cc
              DEPS ssme_reports opencv::core opencv::imgcodecs)
set_tests_properties(e2e_html_browser_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

add_test(NAME e2e_wait_policy
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/wait_policy.sh $<TARGET_FILE:ssme_eval>)
set_tests_properties(e2e_wait_policy PROPERTIES SKIP_RETURN_CODE 77)

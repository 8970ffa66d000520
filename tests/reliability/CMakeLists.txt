# Reliability suites (docs/reliability.md): limits and names as Catch2 units, and the bad-input,
# determinism and output-set scripts that drive the real binaries. Each script builds its inputs
# at run time under the build tree (nothing big is committed).
ssme_add_unit_tests(reliability DEPS ssme_reports ssme_synthetic UNITS limits_test names_test)
set(SSME_RELIABILITY_WORK ${SSME_TEST_BINARY_DIR}/reliability_work)
add_test(NAME reliability_bad_inputs
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/bad_inputs.sh $<TARGET_FILE:ssme_eval>
                 $<TARGET_FILE:ssme_synth> ${SSME_RELIABILITY_WORK}/bad_inputs)
add_test(NAME reliability_determinism
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/determinism.sh $<TARGET_FILE:ssme_eval>
                 $<TARGET_FILE:ssme_synth> ${SSME_RELIABILITY_WORK}/determinism)
add_test(NAME reliability_output_sets
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/output_sets.sh $<TARGET_FILE:ssme_eval>
                 $<TARGET_FILE:ssme_synth> ${SSME_RELIABILITY_WORK}/output_sets)
set_tests_properties(reliability_bad_inputs reliability_determinism reliability_output_sets
                     PROPERTIES TIMEOUT 1200 LABELS reliability)
set_tests_properties(reliability_bad_inputs PROPERTIES COST 100)
set_tests_properties(reliability_determinism PROPERTIES COST 28)
set_tests_properties(reliability_output_sets PROPERTIES COST 25)
set_tests_properties(reliability_limits_test PROPERTIES COST 20)

# Reliability suites of issue 8 that drive the real binaries (docs/reliability.md). The Catch2
# units of this folder (reliability_<unit>_test) are registered by tests/CMakeLists.txt.
# Each script builds its inputs at run time under the build tree (nothing big is committed).
set(SSME_RELIABILITY_WORK ${CMAKE_CURRENT_BINARY_DIR}/reliability_work)
add_test(NAME reliability_bad_inputs
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/bad_inputs.sh $<TARGET_FILE:ssme_eval>
                 $<TARGET_FILE:ssme_synth> ${SSME_RELIABILITY_WORK}/bad_inputs)
add_test(NAME reliability_determinism
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/determinism.sh $<TARGET_FILE:ssme_eval>
                 $<TARGET_FILE:ssme_synth> ${SSME_RELIABILITY_WORK}/determinism)
set_tests_properties(reliability_bad_inputs reliability_determinism
                     PROPERTIES TIMEOUT 1200 LABELS reliability)

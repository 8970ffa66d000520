# schemas/*.schema.json (JSON Schema draft 2020-12) checked against the repo's topology
# descriptors and a tiny generated benchmark run (gt/, pred/, the --out folder, a rebuilt
# leaderboard): run_schema_test.sh generates the data at test time. Debian's /usr/bin/python3
# first: python3-jsonschema installs jsonschema for that interpreter; exit 77 (jsonschema missing)
# reports a skip.
find_program(SSME_SCHEMA_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SSME_SCHEMA_PYTHON3)
  find_program(SSME_SCHEMA_PYTHON3 python3)
endif()
if(SSME_SCHEMA_PYTHON3 AND TARGET ssme_synth AND TARGET ssme_eval)
  add_test(NAME schemas_validate
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_schema_test.sh $<TARGET_FILE:ssme_synth>
                   $<TARGET_FILE:ssme_eval> ${SSME_TEST_BINARY_DIR}/schemas_work
                   ${PROJECT_SOURCE_DIR}/schemas ${PROJECT_SOURCE_DIR})
  set_tests_properties(schemas_validate PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                       ENVIRONMENT "SSME_PYTHON3=${SSME_SCHEMA_PYTHON3}" LABELS schemas)
endif()

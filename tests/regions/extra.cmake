# regions/*.py converters (FLAME_masks.pkl, DECA's landmark_embedding.npy) on synthetic inputs,
# checked through validate_topology. Debian's /usr/bin/python3 first: python3-numpy (./run's
# TEST_PACKAGES) installs numpy for that interpreter; exit 77 (numpy missing) reports a skip.
find_program(SSME_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SSME_PYTHON3)
  find_program(SSME_PYTHON3 python3)
endif()
if(SSME_PYTHON3 AND TARGET validate_topology)
  add_test(NAME regions_converters_test
           COMMAND ${SSME_PYTHON3} ${CMAKE_CURRENT_LIST_DIR}/converters_test.py
                   --scripts ${PROJECT_SOURCE_DIR}/regions
                   --validate $<TARGET_FILE:validate_topology>)
  set_tests_properties(regions_converters_test PROPERTIES SKIP_RETURN_CODE 77)
endif()

# regions/*.py converters (FLAME_masks.pkl, DECA's landmark_embedding.npy) on synthetic inputs,
# checked through validate_topology. Debian's /usr/bin/python3 first: python3-numpy (./run's
# TEST_PACKAGES) installs numpy for that interpreter; exit 77 (numpy missing) reports a skip.
find_program(SSME_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SSME_PYTHON3)
  find_program(SSME_PYTHON3 python3)
endif()
if(SSME_PYTHON3 AND TARGET validate_topology)
  add_test(NAME regions_converters_test
           COMMAND ${SSME_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/converters_test.py
                   --scripts ${PROJECT_SOURCE_DIR}/regions
                   --validate $<TARGET_FILE:validate_topology>)
  set_tests_properties(regions_converters_test PROPERTIES SKIP_RETURN_CODE 77)
endif()
# regions/{tddfa,deep3d,prnet}_to_json.py on files with the upstream structure (a BFM-like
# face), each descriptor checked by validate_topology; "demo" evaluates the synthetic BFM-like
# trackers with converted descriptors against the shipped one. deep3d and demo need scipy
# (python3-scipy, ./run's TEST_PACKAGES) to write and read .mat files; 77 reports a skip.
if(SSME_PYTHON3 AND TARGET ssme_topology AND TARGET validate_topology AND TARGET ssme_eval
   AND TARGET ssme_synth)
  foreach(case tddfa deep3d prnet demo)
    add_test(NAME regions_baseline_converter_${case}
             COMMAND ${SSME_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/baseline_converters_test.py
                     --case ${case} --scripts ${PROJECT_SOURCE_DIR}/regions
                     --bin $<TARGET_FILE_DIR:ssme_topology>
                     --work ${SSME_TEST_BINARY_DIR}/regions_baseline_converter_${case})
    set_tests_properties(regions_baseline_converter_${case} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()

# Label transfer onto new topologies; the measurement on the synthetic FLAME-like and BFM-like
# topologies prints its IoUs and keypoint errors.
ssme_add_unit_tests(regions DEPS ssme_topology_transfer ssme_synthetic UNITS transfer_test)
set_tests_properties(regions_transfer_test PROPERTIES COST 15)
# The ssme_topology program: descriptors from an OBJ and a .bin, checked by validate_topology,
# and its exit codes.
if(TARGET ssme_topology AND TARGET validate_topology)
  add_test(NAME regions_topology_cli
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/topology_cli.sh $<TARGET_FILE:ssme_topology>
                   $<TARGET_FILE:validate_topology> ${SSME_TEST_BINARY_DIR}/regions_topology_cli)
  set_tests_properties(regions_topology_cli PROPERTIES TIMEOUT 600 COST 19)  # under ASan
endif()

# The error map test reads the written TIFF / PNG / .flo files back with OpenCV.
ssme_add_test(metrics_error_map_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/error_map_test.cc
  DEPS ssme_metrics ssme_io opencv::core opencv::imgcodecs opencv::imgproc opencv::video)

# The brute-force evaluation of SPEC 2 (ssme_reference.cc) shares the analytic tests' executable:
# the unity builds (asan preset) then compile the two as one translation unit, parsing and
# instantiating Catch2 and Eigen once.
ssme_add_test(metrics_ssme_test
              SOURCES ${CMAKE_CURRENT_LIST_DIR}/ssme_test.cc ${CMAKE_CURRENT_LIST_DIR}/ssme_reference.cc
              DEPS ${SSME_TEST_DEPS_metrics})

# Likewise the brute-force evaluation of SPEC 3 (chamfer_reference.cc) with the CD tests.
ssme_add_test(metrics_chamfer_test
              SOURCES ${CMAKE_CURRENT_LIST_DIR}/chamfer_test.cc
                      ${CMAKE_CURRENT_LIST_DIR}/chamfer_reference.cc
              DEPS ${SSME_TEST_DEPS_metrics})

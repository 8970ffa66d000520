ssme_add_unit_tests(metrics DEPS ssme_metrics ssme_io
                    UNITS alignment_test closest_point_test gt_render_test raycast_test statistics_test)
# The brute-force evaluation of protocol 2 (ssme_reference.cc) shares the analytic tests'
# executable: the unity builds (asan preset) then compile the two as one translation unit, parsing
# and instantiating Catch2 and Eigen once.
ssme_add_test(metrics_ssme_test
              SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ssme_test.cc ${CMAKE_CURRENT_SOURCE_DIR}/ssme_reference.cc
              DEPS ssme_metrics ssme_io)
# One shared pass over M predictions against a ComputeSsme call per prediction.
ssme_add_test(metrics_ssme_shared_test
              SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ssme_shared_test.cc
              DEPS ssme_metrics ssme_io)
# Likewise the brute-force evaluation of protocol 3 (chamfer_reference.cc) with the CD tests.
ssme_add_test(metrics_chamfer_test
              SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/chamfer_test.cc
                      ${CMAKE_CURRENT_SOURCE_DIR}/chamfer_reference.cc
              DEPS ssme_metrics ssme_io)
set_tests_properties(metrics_chamfer_test PROPERTIES COST 46)  # with its brute-force reference

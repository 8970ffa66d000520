ssme_add_unit_tests(io DEPS ssme_io UNITS dataset_json_test file_io_test krt_test multiface_bin_test obj_test
                    output_set_test ply_test)
# The error export test computes maps of a translating plane with the SSME engine and reads the
# written TIFF / PNG / .flo files back with OpenCV.
ssme_add_test(io_error_export_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/error_export_test.cc
  DEPS ssme_io ssme_metrics opencv::core opencv::imgcodecs opencv::imgproc opencv::video)

# The error map test reads the written TIFF / PNG / .flo files back with OpenCV.
ssme_add_test(metrics_error_map_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/error_map_test.cc
  DEPS ssme_metrics ssme_io opencv::core opencv::imgcodecs opencv::imgproc opencv::video)

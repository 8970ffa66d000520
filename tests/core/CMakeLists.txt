ssme_add_unit_tests(core DEPS ssme_core UNITS closest_name_test error_test mesh_test)
# The projection test compares against OpenCV's calib3d (see opencv_calib3d_shim.h).
find_library(SSME_OPENCV_CALIB3D_RUNTIME NAMES libopencv_calib3d.so.406 opencv_calib3d REQUIRED)
ssme_add_test(core_camera_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/camera_test.cc
  DEPS ssme_core opencv::core ${SSME_OPENCV_CALIB3D_RUNTIME})

# The projection test compares against OpenCV's calib3d (see opencv_calib3d_shim.h).
find_library(SSME_OPENCV_CALIB3D_RUNTIME NAMES libopencv_calib3d.so.406 opencv_calib3d REQUIRED)
ssme_add_test(core_camera_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/camera_test.cc
  DEPS ssme_core opencv::core ${SSME_OPENCV_CALIB3D_RUNTIME})

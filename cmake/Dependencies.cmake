# Third-party dependencies, all from Debian 12 packages (see README.md, "Dependencies").
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3.13 REQUIRED)
find_package(TBB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 REQUIRED)
find_package(Catch2 2 REQUIRED)

# Debian's libopencv-*-dev module packages ship no OpenCVConfig.cmake (only the meta package
# libopencv-dev, which pulls in GUI stacks, does). Import just the modules we use.
find_path(SSME_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_path(SSME_OPENCV_CONFIG_INCLUDE_DIR opencv2/cvconfig.h
          PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE} PATH_SUFFIXES opencv4)
foreach(module core imgproc imgcodecs video)
  find_library(SSME_OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(opencv::${module} SHARED IMPORTED)
  set_target_properties(opencv::${module} PROPERTIES
    IMPORTED_LOCATION ${SSME_OPENCV_${module}_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES "${SSME_OPENCV_INCLUDE_DIR};${SSME_OPENCV_CONFIG_INCLUDE_DIR}")
endforeach()

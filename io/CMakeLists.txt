# File readers and writers: OBJ, PLY, Multiface .bin and KRT, the JSON files of protocol 5,
# size-limited reads and atomic writes, PNG headers, and the error exports (PNG / TIFF / .flo
# maps, PLY).
ssme_add_library(ssme_io
  SOURCES dataset_json.cc error_export.cc file_io.cc krt.cc mesh_io.cc output_set.cc png_io.cc
  PUBLIC_DEPS ssme_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv::core opencv::imgproc opencv::imgcodecs opencv::video)

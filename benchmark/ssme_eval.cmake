# The ssme_eval command line (issue 7): a thin main over ssme_benchmark (runner) and ssme_reports.
# The runner renders error maps to PNG (OpenCV) and stamps results with the project version.
target_link_libraries(ssme_benchmark PRIVATE opencv::core opencv::imgcodecs)
target_compile_definitions(ssme_benchmark PRIVATE SSME_VERSION="${PROJECT_VERSION}")

add_executable(ssme_eval ${CMAKE_CURRENT_SOURCE_DIR}/ssme_eval_main.cc)
target_link_libraries(ssme_eval PRIVATE ssme_reports ssme_benchmark CLI11::CLI11 ssme_options)
set_target_properties(ssme_eval PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmark)

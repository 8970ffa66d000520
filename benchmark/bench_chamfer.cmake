# bench_chamfer: one CD frame at Multiface scale (7306 GT vertices against a ~10k-triangle
# prediction, full ICP) on one core (issue 4 item 7). bench_chamfer.cc holds a main(): keep it out
# of the ssme_benchmark library built from this folder.
get_target_property(ssme_benchmark_type ssme_benchmark TYPE)
if(NOT ssme_benchmark_type STREQUAL "INTERFACE_LIBRARY")
  get_target_property(ssme_benchmark_sources ssme_benchmark SOURCES)
  list(FILTER ssme_benchmark_sources EXCLUDE REGEX "bench_chamfer\\.cc$")
  set_property(TARGET ssme_benchmark PROPERTY SOURCES ${ssme_benchmark_sources})
endif()
if(SSME_BUILD_BENCH_PROGRAMS)
  add_executable(bench_chamfer ${CMAKE_CURRENT_SOURCE_DIR}/bench_chamfer.cc)
  target_link_libraries(bench_chamfer PRIVATE ssme_metrics fmt::fmt TBB::tbb OpenMP::OpenMP_CXX
                                              ssme_options)
  set_target_properties(bench_chamfer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmark)
endif()

# bench_ssme: the SSME engine on a Multiface-scale synthetic sequence (issue 3 item 7).
# bench_ssme.cc holds a main(): keep it out of the ssme_benchmark library built from this folder.
get_target_property(ssme_benchmark_type ssme_benchmark TYPE)
if(NOT ssme_benchmark_type STREQUAL "INTERFACE_LIBRARY")
  get_target_property(ssme_benchmark_sources ssme_benchmark SOURCES)
  list(FILTER ssme_benchmark_sources EXCLUDE REGEX "bench_ssme\\.cc$")
  set_property(TARGET ssme_benchmark PROPERTY SOURCES ${ssme_benchmark_sources})
endif()
if(SSME_BUILD_BENCH_PROGRAMS)
  add_executable(bench_ssme ${CMAKE_CURRENT_SOURCE_DIR}/bench_ssme.cc)
  target_link_libraries(bench_ssme PRIVATE ssme_metrics embree OpenMP::OpenMP_CXX CLI11::CLI11 fmt::fmt
                                           ssme_options)
  set_target_properties(bench_ssme PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmark)
endif()

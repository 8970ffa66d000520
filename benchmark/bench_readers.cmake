# bench_readers: median read times of OBJ / binary PLY / .bin for a Multiface-sized mesh (issue 2.3).
if(SSME_BUILD_BENCH_PROGRAMS)
  add_executable(bench_readers ${CMAKE_CURRENT_SOURCE_DIR}/bench_readers_main.cc)
  target_link_libraries(bench_readers PRIVATE ssme_io ssme_options)
  set_target_properties(bench_readers PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmark)
endif()

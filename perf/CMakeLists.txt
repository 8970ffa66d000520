# Performance programs: each prints figures (throughput, wall time, memory) of one stage at
# Multiface scale. Each answers --help (-h) with its usage; tests/e2e checks that (perf_help), and
# no test runs them otherwise. The sanitizer build skips them.
function(ssme_add_perf_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} fmt::fmt ssme_options)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

# The SSME engine on a paper-scale synthetic sequence (rays/s, pixel-windows/s, wall, RSS).
ssme_add_perf_program(bench_ssme SOURCES bench_ssme.cc
                      DEPS ssme_metrics embree OpenMP::OpenMP_CXX CLI11::CLI11)
# One CD frame at Multiface scale (7306 GT vertices against a ~10k-triangle prediction, full ICP).
ssme_add_perf_program(bench_chamfer SOURCES bench_chamfer.cc
                      DEPS ssme_metrics TBB::tbb OpenMP::OpenMP_CXX CLI11::CLI11)
# Median read times of OBJ / binary PLY / .bin for a Multiface-sized mesh.
ssme_add_perf_program(bench_readers SOURCES bench_readers.cc DEPS ssme_io CLI11::CLI11)
# The report of a full benchmark (86 sequences x 15 entries with maps): write time, report.html
# size, headless Chromium load time.
ssme_add_perf_program(bench_report SOURCES bench_report.cc DEPS ssme_reports CLI11::CLI11)

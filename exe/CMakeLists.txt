# The programs: each main is a thin Run<Program>(argc, argv) over the libraries. They are built
# into <build>/bin, and installed with the shipped topology descriptors beside them (share/).
function(ssme_add_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} CLI11::CLI11 ssme_options)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

ssme_add_program(ssme_eval SOURCES ssme_eval.cc DEPS ssme_reports ssme_benchmark)
ssme_add_program(ssme_synth SOURCES ssme_synth.cc DEPS ssme_synthetic)
ssme_add_program(validate_topology SOURCES validate_topology.cc DEPS ssme_regions ssme_io)
# The transfer library takes the reference as input; the program gets the default one (the
# synthetic GT face) from the synthetic model.
ssme_add_program(ssme_topology SOURCES ssme_topology.cc
                 DEPS ssme_topology_transfer ssme_synthetic ssme_io)
install(PROGRAMS demo.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/ssme RENAME ssme_demo.sh)

# Topology descriptors shipped with the project, and name -> path resolution for them.
ssme_add_module(ssme_regions PUBLIC_DEPS ssme_io)
target_compile_definitions(ssme_regions PRIVATE SSME_REGIONS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# Executables of this folder (e.g. validate.cmake: validate_topology).
file(GLOB ssme_regions_fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(fragment ${ssme_regions_fragments})
  include(${fragment})
endforeach()

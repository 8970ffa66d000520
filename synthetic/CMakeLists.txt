# Synthetic Multiface-style subset: face mesh, motion, rig, simulated trackers (issue 6).
ssme_add_module(ssme_synthetic PUBLIC_DEPS ssme_io ssme_regions)
file(GLOB synthetic_fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(fragment ${synthetic_fragments})
  include(${fragment})
endforeach()

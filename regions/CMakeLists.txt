# Topology descriptors shipped with the project, and name -> path resolution for them.
ssme_add_library(ssme_regions SOURCES shipped.cc PUBLIC_DEPS ssme_io)
# Descriptors for new topologies by label transfer from a reference mesh (topology_transfer.h):
# alignment, non-rigid ICP and closest points use the metrics library. A target of its own, so
# that the adapters (which link ssme_regions) do not link the metrics.
ssme_add_library(ssme_topology_transfer SOURCES topology_transfer.cc
                 PUBLIC_DEPS ssme_core ssme_metrics
                 PRIVATE_DEPS nanoflann::nanoflann OpenMP::OpenMP_CXX)

# The shipped descriptors sit in share/ssme/regions of the build tree as of the install tree, where
# the programs look for them relative to their own bin/ folder (regions/shipped.h).
# prnet.json: PRNet's and SADRNet's UV topology (MIT-licensed source files, prnet.NOTICE).
set(SSME_SHIPPED_DESCRIPTORS synthetic_gt.json synthetic_flame_like.json synthetic_bfm_like.json
                             prnet.json)
foreach(descriptor ${SSME_SHIPPED_DESCRIPTORS})
  configure_file(${descriptor} ${CMAKE_BINARY_DIR}/share/ssme/regions/${descriptor} COPYONLY)
endforeach()
install(FILES ${SSME_SHIPPED_DESCRIPTORS} prnet.NOTICE
        DESTINATION ${CMAKE_INSTALL_DATADIR}/ssme/regions)
# The Python package carries them too (python/CMakeLists.txt).
set(SSME_SHIPPED_DESCRIPTORS ${SSME_SHIPPED_DESCRIPTORS} PARENT_SCOPE)
# The converters from the methods' published files; the baseline ones import converter_common.py
# from their own folder.
install(PROGRAMS flame_masks_to_json.py landmark_embedding_to_json.py tddfa_to_json.py
                 deep3d_to_json.py prnet_to_json.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/ssme/regions/converters)
install(FILES converter_common.py DESTINATION ${CMAKE_INSTALL_DATADIR}/ssme/regions/converters)

# Synthetic Multiface-style subset: face mesh, motion, rig, simulated trackers; the same subjects
# laid out as a Multiface download (multiface_tree).
ssme_add_library(ssme_synthetic
  SOURCES canonical_face_data.cc face_model.cc generator.cc motion.cc multiface_tree.cc rig.cc
  PUBLIC_DEPS ssme_io ssme_regions)

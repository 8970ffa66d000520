# Core types: meshes, cameras, topologies, frame sources, error maps, errors, name hints.
ssme_add_library(ssme_core
  SOURCES camera.cc closest_name.cc error.cc mesh.cc sequence.cc thread_policy.cc topology.cc
  PUBLIC_DEPS Eigen3::Eigen fmt::fmt)

# Core types: meshes, cameras, topologies, frame sources, errors.
ssme_add_module(ssme_core PUBLIC_DEPS Eigen3::Eigen fmt::fmt)

# validate_topology: checks a topology descriptor, optionally against a mesh (regions/README.md).
add_executable(validate_topology ${CMAKE_CURRENT_LIST_DIR}/validate_topology_main.cc)
target_link_libraries(validate_topology PRIVATE ssme_regions ssme_io ssme_options CLI11::CLI11)

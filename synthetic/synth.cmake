# ssme_synth: generates the synthetic Multiface-style subset (demo / full / tiny) and the shipped
# synthetic topology descriptors.
add_executable(ssme_synth ${CMAKE_CURRENT_SOURCE_DIR}/ssme_synth_main.cc)
target_link_libraries(ssme_synth PRIVATE ssme_synthetic CLI11::CLI11 fmt::fmt ssme_options)

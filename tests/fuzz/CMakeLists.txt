# libFuzzer targets (preset "fuzz", clang). Seed corpora live in tests/fuzz/corpus/<target>/;
# .ci/fuzz.sh builds and runs every target for a bounded time (docs/reliability.md).
set(SSME_FUZZ_TARGETS fuzz_obj fuzz_ply fuzz_krt fuzz_topology_json fuzz_dataset_json
                      fuzz_ground_truth fuzz_adapters)
set(SSME_FUZZ_DEPS_fuzz_ground_truth ssme_adapters)
set(SSME_FUZZ_DEPS_fuzz_adapters ssme_adapters)
foreach(target ${SSME_FUZZ_TARGETS})
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE ssme_io ${SSME_FUZZ_DEPS_${target}} ssme_options)
  # The libraries are built with -fsanitize=fuzzer-no-link (preset); the target adds the driver.
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(ssme_fuzzers DEPENDS ${SSME_FUZZ_TARGETS})

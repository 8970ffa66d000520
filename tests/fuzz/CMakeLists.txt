# libFuzzer targets (preset "fuzz", clang). Seed corpora live in tests/fuzz/corpus/<target>/.
foreach(target fuzz_obj fuzz_ply fuzz_krt fuzz_topology_json)
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE ssme_io ssme_options)
  # The libraries are built with -fsanitize=fuzzer-no-link (preset); the target adds the driver.
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

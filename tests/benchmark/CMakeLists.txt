ssme_add_unit_tests(benchmark DEPS ssme_benchmark UNITS aggregate_test progress_test result_codec_test)
# The view directions of the synthetic rig's cameras (synthetic/rig.h).
ssme_add_test(benchmark_statistics_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/statistics_test.cc
              DEPS ssme_benchmark ssme_synthetic)
# Shared passes against EvaluatePair on the synthetic tiny tree.
ssme_add_test(benchmark_runner_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/runner_test.cc
              DEPS ssme_benchmark ssme_synthetic)
# Among the longest under the sanitizers: started early so that it does not end the suite alone.
set_tests_properties(benchmark_runner_test PROPERTIES COST 40)

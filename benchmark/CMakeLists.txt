# The benchmark runner: plans a run over a GT tree and a prediction tree, evaluates every
# (entry, sequence) pair, caches, shards and aggregates (protocol 4, 5.17).
ssme_add_library(ssme_benchmark
  SOURCES aggregate.cc cache.cc check.cc progress.cc result_codec.cc results.cc runner.cc
          method_init.cc selection.cc statistics.cc
  PUBLIC_DEPS ssme_adapters ssme_metrics
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
# Results are stamped with the project version.
target_compile_definitions(ssme_benchmark PRIVATE SSME_VERSION="${PROJECT_VERSION}")

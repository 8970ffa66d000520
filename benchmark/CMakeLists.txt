# The benchmark runner library, the ssme_eval CLI (thin), and performance programs bench_*.
ssme_add_module(ssme_benchmark PUBLIC_DEPS ssme_adapters ssme_metrics PRIVATE_DEPS OpenMP::OpenMP_CXX)
file(GLOB bench_fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(fragment ${bench_fragments})
  include(${fragment})
endforeach()

# Ground truth and prediction adapters: files -> FrameSources of meshes with cameras (protocol 5),
# the adapters' camera conventions as functions (camera_conventions.h); the benchmark.json of a Multiface download (multiface_prepare, protocol 5.20).
ssme_add_library(ssme_adapters
  SOURCES adapter_common.cc camera_conventions.cc ground_truth.cc hrn_adapter.cc mpt_adapter.cc
          multiface_prepare.cc ortho_crop_adapter.cc perspective_adapter.cc prediction.cc
          screen_adapter.cc temporal_filter.cc
  PUBLIC_DEPS ssme_io ssme_regions)

# Ground truth and prediction adapters: files -> FrameSources of meshes with cameras (SPEC 5).
ssme_add_module(ssme_adapters PUBLIC_DEPS ssme_io ssme_regions)

# File readers and writers: OBJ, PLY, Multiface .bin and KRT, the JSON files of SPEC 5.
ssme_add_module(ssme_io PUBLIC_DEPS ssme_core nlohmann_json::nlohmann_json)

#pragma once

// Topology references of benchmark.json and method.json (protocol 5): "a path relative to the GT
// (or method) folder, or a name shipped in regions/".

#include <string>
#include <vector>

#include "core/topology.h"

namespace ssme {

// The folder holding the shipped descriptors (<name>.json): $SSME_REGIONS_DIR when set, else
// share/ssme/regions beside the running program's bin/ folder (protocol 5.14).
std::string ShippedRegionsDir();

// The names of the shipped descriptors (the <name>.json files of ShippedRegionsDir()), sorted;
// empty when the folder cannot be listed. For messages that say what a reference may be.
std::vector<std::string> ShippedTopologyNames();

// Resolves `reference` against `base_dir` first, then against the shipped descriptors
// (`<name>` or `<name>.json`). Throws InputError naming `where` if neither exists.
std::string ResolveTopologyPath(const std::string& reference, const std::string& base_dir,
                                const std::string& where);

// ResolveTopologyPath + ReadTopologyJson.
Topology LoadTopology(const std::string& reference, const std::string& base_dir,
                      const std::string& where);

}  // namespace ssme

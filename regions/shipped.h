#pragma once

// Topology references of benchmark.json and method.json (SPEC 5): "a path relative to the GT
// (or method) folder, or a name shipped in regions/".

#include <string>

#include "core/topology.h"

namespace ssme {

// The folder holding the shipped descriptors (<name>.json).
std::string ShippedRegionsDir();

// Resolves `reference` against `base_dir` first, then against the shipped descriptors
// (`<name>` or `<name>.json`). Throws InputError naming `where` if neither exists.
std::string ResolveTopologyPath(const std::string& reference, const std::string& base_dir,
                                const std::string& where);

// ResolveTopologyPath + ReadTopologyJson.
Topology LoadTopology(const std::string& reference, const std::string& base_dir,
                      const std::string& where);

}  // namespace ssme

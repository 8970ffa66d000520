#include "core/topology.h"

namespace ssme {

int Topology::RegionIndex(const std::string& region) const {
  for (size_t r = 0; r < region_names.size(); ++r) {
    if (region_names[r] == region) return static_cast<int>(r);
  }
  return -1;
}

std::vector<uint32_t> Topology::VertexRegionMasks() const {
  std::vector<uint32_t> masks(num_vertices, 0);
  for (size_t r = 0; r < region_vertices.size() && r < 32; ++r) {
    for (uint32_t v : region_vertices[r]) {
      if (v < num_vertices) masks[v] |= 1u << r;
    }
  }
  return masks;
}

}  // namespace ssme

#pragma once

// A mesh topology descriptor (protocol 5): vertex count, named regions, the seven NoW keypoints
// and, optionally, the triangles (for Multiface .bin meshes, which carry none).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace ssme {

// A keypoint is a point on a triangle: sum_k bary[k] * X[vertices[k]]. A vertex keypoint i is
// stored as vertices {i, i, i}, bary {1, 0, 0}.
struct SurfacePoint {
  std::array<uint32_t, 3> vertices{};
  std::array<double, 3> bary{1, 0, 0};

  template <typename Vec3>
  Eigen::Vector3d Evaluate(const std::vector<Vec3>& positions) const {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) p += bary[k] * positions[vertices[k]].template cast<double>();
    return p;
  }
};

// NoW order (protocol 3.1): right-eye outer, right-eye inner, left-eye inner, left-eye outer,
// subnasale, right mouth corner, left mouth corner.
inline constexpr int kNumKeypoints = 7;

struct Topology {
  std::string name;
  uint32_t num_vertices = 0;
  // Regions in the order of the descriptor file.
  std::vector<std::string> region_names;
  std::vector<std::vector<uint32_t>> region_vertices;
  std::vector<SurfacePoint> keypoints7;  // empty if the descriptor has none
  std::optional<std::vector<Triangle>> triangles;

  // Index of a region by name, or -1.
  int RegionIndex(const std::string& region) const;
  bool HasRegion(const std::string& region) const { return RegionIndex(region) >= 0; }
  // Per vertex, a bit mask of the regions (bit r = region_names[r]); at most 32 regions.
  std::vector<uint32_t> VertexRegionMasks() const;
};

}  // namespace ssme

#include "core/mesh.h"

#include <fmt/format.h>

#include <cmath>

#include "core/error.h"

namespace ssme {

void ValidateMesh(const TriangleMesh& mesh, const std::string& source) {
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw InputError(fmt::format("{}: vertex {} is not finite ({}, {}, {})", source, i,
                                   mesh.vertices[i].x(), mesh.vertices[i].y(),
                                   mesh.vertices[i].z()));
    }
  }
  const size_t n = mesh.vertices.size();
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (uint32_t index : mesh.triangles[f]) {
      if (index >= n) {
        throw InputError(fmt::format("{}: triangle {} uses vertex {} but the mesh has {} vertices",
                                     source, f, index, n));
      }
    }
  }
}

void ComputeBounds(const std::vector<Eigen::Vector3f>& vertices, Eigen::Vector3f* min,
                   Eigen::Vector3f* max) {
  min->setConstant(INFINITY);
  max->setConstant(-INFINITY);
  for (const Eigen::Vector3f& v : vertices) {
    *min = min->cwiseMin(v);
    *max = max->cwiseMax(v);
  }
}

}  // namespace ssme

#pragma once

// Triangle meshes with float vertices and uint32 triangles. Triangles are two-sided for
// ray hits (protocol 1); winding only matters for normals.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ssme {

using Triangle = std::array<uint32_t, 3>;

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Triangle> triangles;
  // Optional per-vertex colours in [0, 1] (OBJ "v x y z r g b", PLY red/green/blue); empty if
  // absent.
  std::vector<Eigen::Vector3f> colors;

  size_t NumVertices() const { return vertices.size(); }
  size_t NumTriangles() const { return triangles.size(); }
};

// Throws InputError naming `source` if a vertex is not finite or a triangle index is out of range.
void ValidateMesh(const TriangleMesh& mesh, const std::string& source);

// Axis-aligned bounds of the vertices; undefined for an empty mesh.
void ComputeBounds(const std::vector<Eigen::Vector3f>& vertices, Eigen::Vector3f* min,
                   Eigen::Vector3f* max);

}  // namespace ssme

#include "metrics/gt_render.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace ssme {
namespace {

// Area-weighted vertex normals in the mesh's frame (unnormalised sums of the faces' cross
// products, whose length is twice the face's area).
std::vector<Eigen::Vector3d> GtRenderVertexNormals(const std::vector<Eigen::Vector3f>& vertices,
                                                   const std::vector<Triangle>& triangles) {
  std::vector<Eigen::Vector3d> normals(vertices.size(), Eigen::Vector3d::Zero());
  for (const Triangle& tri : triangles) {
    const Eigen::Vector3d a = vertices[tri[0]].cast<double>();
    const Eigen::Vector3d n =
        (vertices[tri[1]].cast<double>() - a).cross(vertices[tri[2]].cast<double>() - a);
    for (uint32_t v : tri) normals[v] += n;
  }
  return normals;
}

// The unit direction of the ray through a hit at `point` (mesh frame): from the camera centre for
// a pinhole camera, A^-1 e3 for an orthographic one (protocol 1.3 rays).
Eigen::Vector3d GtRenderRayDirection(const Camera& camera, const Eigen::Vector3d& point) {
  if (const auto* pinhole = std::get_if<PinholeCamera>(&camera)) {
    const Rigid3d world_from_cam = pinhole->cam_from_world.Inverse();
    return (point - world_from_cam.translation).normalized();
  }
  const auto& ortho = std::get<OrthographicCamera>(camera);
  return ortho.A.inverse().col(2).normalized();
}

}  // namespace

GtRender RenderGt(const MeshFrame& frame, const std::vector<Triangle>& triangles,
                  const std::vector<uint32_t>& vertex_regions, uint32_t box_regions,
                  const SampleGrid& grid, int num_threads) {
  const size_t num_vertices = frame.vertices.size();
  if (vertex_regions.size() != num_vertices) {
    throw InputError(fmt::format("GT render: {} vertex region masks for a mesh of {} vertices",
                                 vertex_regions.size(), num_vertices));
  }
  for (const Triangle& tri : triangles) {
    for (uint32_t v : tri) {
      if (v >= num_vertices) {
        throw InputError(
            fmt::format("GT render: triangle index {} >= {} vertices", v, num_vertices));
      }
    }
  }
  GtRender render;
  render.width = grid.cols;
  render.height = grid.rows;
  render.shade.assign(grid.Size(), std::numeric_limits<float>::quiet_NaN());
  std::vector<Eigen::Vector3f> view(num_vertices);
  for (size_t i = 0; i < num_vertices; ++i) {
    view[i] = ToView(frame.camera, frame.vertices[i].cast<double>()).cast<float>();
  }
  const ViewScene scene(view, triangles);
  RayTable ray_table;
  std::vector<RayHit> hits(grid.Size());
  const CastStats cast = CastRays(scene, frame.camera, grid, &ray_table, num_threads, &hits);
  if (cast.rect.Empty()) return render;
  const std::vector<Eigen::Vector3d> normals = GtRenderVertexNormals(frame.vertices, triangles);
  SampleRect box{grid.cols, 0, grid.rows, 0};
  for (int b = cast.rect.b0; b < cast.rect.b1; ++b) {
    for (int a = cast.rect.a0; a < cast.rect.a1; ++a) {
      const RayHit& hit = hits[grid.Index(a, b)];
      if (hit.prim == kNoHit) continue;
      const Triangle& tri = triangles[hit.prim];
      const double w[3] = {1.0 - hit.u - hit.v, hit.u, hit.v};
      Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
      int label = 0;  // protocol 2.4: the vertex of largest weight, the first of equal ones
      for (int k = 0; k < 3; ++k) {
        point += w[k] * frame.vertices[tri[k]].cast<double>();
        normal += w[k] * normals[tri[k]].normalized();
        if (w[k] > w[label]) label = k;
      }
      const double cosine =
          normal.norm() > 0
              ? std::abs(normal.normalized().dot(GtRenderRayDirection(frame.camera, point)))
              : 0.0;
      render.shade[grid.Index(a, b)] = static_cast<float>(0.2 + 0.8 * std::min(cosine, 1.0));
      if (vertex_regions[tri[label]] & box_regions) {
        box.a0 = std::min(box.a0, a);
        box.a1 = std::max(box.a1, a + 1);
        box.b0 = std::min(box.b0, b);
        box.b1 = std::max(box.b1, b + 1);
      }
    }
  }
  if (!box.Empty()) render.face_box = box;
  return render;
}

}  // namespace ssme

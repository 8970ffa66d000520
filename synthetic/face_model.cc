#include "synthetic/face_model.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include "synthetic/canonical_face.h"

namespace ssme::synthetic {
namespace {

// Inner-lip contour (upper: 78 191 80 81 82 13 312 311 310 415 308; lower: 95 88 178 87 14 317
// 402 318 324). The canonical mesh closes the mouth with the 18 triangles whose three vertices all
// lie on it; removing them opens the mouth so that the jaw can drop without stretching a membrane.
const std::set<uint32_t> kInnerLips = {78,  191, 80, 81,  82, 13, 312, 311, 310, 415,
                                       308, 95,  88, 178, 87, 14, 317, 402, 318, 324};

struct BaseLabels {
  // Canonical vertex -> regions, in the order face, eyes, nose, mouth.
  std::vector<std::vector<bool>> member;  // [region][vertex]
};

const std::vector<std::string> kFaceRegions = {"face", "eyes", "nose", "mouth"};

std::vector<Triangle> OpenMouthTriangles() {
  std::vector<Triangle> tris;
  for (int f = 0; f < kCanonicalNumTriangles; ++f) {
    Triangle t = {kCanonicalTriangles[3 * f], kCanonicalTriangles[3 * f + 1],
                  kCanonicalTriangles[3 * f + 2]};
    if (kInnerLips.count(t[0]) && kInnerLips.count(t[1]) && kInnerLips.count(t[2])) continue;
    tris.push_back(t);
  }
  return tris;
}

std::vector<Eigen::Vector3d> CanonicalRest() {
  std::vector<Eigen::Vector3d> v(kCanonicalNumVertices);
  for (int i = 0; i < kCanonicalNumVertices; ++i) {
    v[i] = Eigen::Vector3d(kCanonicalVerticesMm[3 * i], kCanonicalVerticesMm[3 * i + 1],
                           kCanonicalVerticesMm[3 * i + 2]);
  }
  return v;
}

// Region labels on the canonical mesh:
//   face  every canonical vertex (the model is a face mask: forehead to chin, cheek to cheek);
//   eyes  MediaPipe's LEFT_EYE / RIGHT_EYE contours and their one-ring (the eyelids);
//   mouth FACEMESH_LIPS (outer and inner lip contours; the lips lie between them);
//   nose  no MediaPipe group: the vertices protruding from the face centre, |x| <= 21 mm,
//         -23 <= y <= 34 mm (below the nasion 168 at y = 32.7, above the subnasale 2 at y = -20.9),
//         z >= 50 - 0.6 |x| mm, minus the eye region.
BaseLabels CanonicalLabels(const std::vector<Eigen::Vector3d>& rest,
                           const std::vector<Triangle>& tris) {
  const size_t n = rest.size();
  BaseLabels labels;
  labels.member.assign(kFaceRegions.size(), std::vector<bool>(n, false));
  std::fill(labels.member[0].begin(), labels.member[0].end(), true);

  std::vector<bool> eye_contour(n, false);
  for (uint32_t i : kFacemeshLeftEye) eye_contour[i] = true;
  for (uint32_t i : kFacemeshRightEye) eye_contour[i] = true;
  for (const Triangle& t : tris) {
    if (eye_contour[t[0]] || eye_contour[t[1]] || eye_contour[t[2]]) {
      for (uint32_t i : t) labels.member[1][i] = true;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = rest[i];
    const bool nose = std::abs(p.x()) <= 21 && p.y() >= -23 && p.y() <= 34 &&
                      p.z() >= 50 - 0.6 * std::abs(p.x()) && !labels.member[1][i];
    labels.member[2][i] = nose;
  }
  for (uint32_t i : kFacemeshLips) labels.member[3][i] = true;
  return labels;
}

// Labels of subdivided vertices: a vertex is in a region iff all its parents are.
std::vector<std::vector<bool>> PropagateLabels(const std::vector<std::vector<bool>>& member,
                                               const std::vector<std::vector<uint32_t>>& parents) {
  std::vector<std::vector<bool>> out(member.size(), std::vector<bool>(parents.size(), false));
  for (size_t r = 0; r < member.size(); ++r) {
    for (size_t v = 0; v < parents.size(); ++v) {
      bool all = true;
      for (uint32_t p : parents[v]) all = all && member[r][p];
      out[r][v] = all;
    }
  }
  return out;
}

// Appends the ear flaps as (nu + 1) x (nv + 1) grids; returns the ear vertex ids.
std::vector<uint32_t> AppendEars(int nu, int nv, std::vector<Eigen::Vector3d>* rest,
                                 std::vector<Triangle>* tris) {
  std::vector<uint32_t> ids;
  for (int side : {-1, 1}) {
    const uint32_t base = static_cast<uint32_t>(rest->size());
    for (int i = 0; i <= nu; ++i) {
      for (int j = 0; j <= nv; ++j) {
        ids.push_back(static_cast<uint32_t>(rest->size()));
        rest->push_back(EarPoint(side, static_cast<double>(i) / nu, static_cast<double>(j) / nv));
      }
    }
    auto id = [&](int i, int j) { return base + static_cast<uint32_t>(i * (nv + 1) + j); };
    for (int i = 0; i < nu; ++i) {
      for (int j = 0; j < nv; ++j) {
        tris->push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        tris->push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  }
  return ids;
}

FaceModel Assemble(const std::string& name, std::vector<Eigen::Vector3d> rest,
                   std::vector<Triangle> tris, const std::vector<std::vector<bool>>& member,
                   const std::vector<uint32_t>& ears) {
  FaceModel model;
  model.topology.name = name;
  for (size_t r = 0; r < kFaceRegions.size(); ++r) {
    std::vector<uint32_t> ids;
    for (size_t v = 0; v < member[r].size(); ++v) {
      if (member[r][v]) ids.push_back(static_cast<uint32_t>(v));
    }
    model.topology.region_names.push_back(kFaceRegions[r]);
    model.topology.region_vertices.push_back(std::move(ids));
  }
  if (!ears.empty()) {
    model.topology.region_names.push_back("ears");
    model.topology.region_vertices.push_back(ears);
  }
  for (uint32_t k : kKeypointVertices) {
    SurfacePoint p;
    p.vertices = {k, k, k};
    model.topology.keypoints7.push_back(p);
  }
  model.topology.num_vertices = static_cast<uint32_t>(rest.size());
  model.rest = std::move(rest);
  model.triangles = std::move(tris);
  return model;
}

}  // namespace

TriangleMesh CanonicalMesh() {
  TriangleMesh mesh;
  for (const Eigen::Vector3d& p : CanonicalRest()) mesh.vertices.push_back(p.cast<float>());
  for (int f = 0; f < kCanonicalNumTriangles; ++f) {
    mesh.triangles.push_back({kCanonicalTriangles[3 * f], kCanonicalTriangles[3 * f + 1],
                              kCanonicalTriangles[3 * f + 2]});
  }
  return mesh;
}

void LoopSubdivide(const std::vector<Eigen::Vector3d>& vertices,
                   const std::vector<Triangle>& triangles,
                   std::vector<Eigen::Vector3d>* out_vertices, std::vector<Triangle>* out_triangles,
                   std::vector<std::vector<uint32_t>>* parents) {
  const uint32_t n = static_cast<uint32_t>(vertices.size());
  struct Edge {
    uint32_t id = 0;
    std::vector<uint32_t> opposite;
  };
  std::map<std::pair<uint32_t, uint32_t>, Edge> edges;
  std::vector<std::pair<uint32_t, uint32_t>> edge_order;
  std::vector<Triangle> tris;
  tris.reserve(4 * triangles.size());
  for (const Triangle& t : triangles) {
    uint32_t mid[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      const auto key = std::minmax(a, b);
      auto [it, inserted] = edges.try_emplace({key.first, key.second});
      if (inserted) {
        it->second.id = n + static_cast<uint32_t>(edge_order.size());
        edge_order.push_back({key.first, key.second});
      }
      it->second.opposite.push_back(c);
      mid[k] = it->second.id;
    }
    tris.push_back({t[0], mid[0], mid[2]});
    tris.push_back({mid[0], t[1], mid[1]});
    tris.push_back({mid[2], mid[1], t[2]});
    tris.push_back({mid[0], mid[1], mid[2]});
  }

  // Neighbours in edge order (a fixed summation order), and boundary neighbours.
  std::vector<std::vector<uint32_t>> neighbours(n), boundary(n);
  for (const auto& key : edge_order) {
    const Edge& e = edges.at(key);
    neighbours[key.first].push_back(key.second);
    neighbours[key.second].push_back(key.first);
    if (e.opposite.size() == 1) {
      boundary[key.first].push_back(key.second);
      boundary[key.second].push_back(key.first);
    }
  }

  std::vector<Eigen::Vector3d> out(n + edge_order.size());
  parents->assign(out.size(), {});
  for (uint32_t v = 0; v < n; ++v) {
    (*parents)[v] = {v};
    if (boundary[v].size() == 2) {
      out[v] = 0.75 * vertices[v] + 0.125 * (vertices[boundary[v][0]] + vertices[boundary[v][1]]);
    } else if (!boundary[v].empty() || neighbours[v].empty()) {
      out[v] = vertices[v];  // a corner or non-manifold boundary vertex stays put
    } else {
      const double k = static_cast<double>(neighbours[v].size());
      const double beta = neighbours[v].size() == 3 ? 3.0 / 16.0 : 3.0 / (8.0 * k);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (uint32_t u : neighbours[v]) sum += vertices[u];
      out[v] = (1.0 - k * beta) * vertices[v] + beta * sum;
    }
  }
  for (const auto& key : edge_order) {
    const Edge& e = edges.at(key);
    const Eigen::Vector3d& a = vertices[key.first];
    const Eigen::Vector3d& b = vertices[key.second];
    if (e.opposite.size() == 2) {
      out[e.id] = 0.375 * (a + b) + 0.125 * (vertices[e.opposite[0]] + vertices[e.opposite[1]]);
    } else {
      out[e.id] = 0.5 * (a + b);
    }
    (*parents)[e.id] = {key.first, key.second};
  }
  *out_vertices = std::move(out);
  *out_triangles = std::move(tris);
}

// Ear flap: root curve just inside the side of the mask (x = +-74 mm, behind the face oval's side
// vertices 234 / 454 at x = +-76.6, z = -24.4), from y = -20 (the level of the subnasale) to y = 40
// (the eyebrows), as on a real head. The flap extends 30 mm backwards and 25 degrees away from the
// head, is cupped 4 mm (the concha) and its rim curls 3 mm outwards.
Eigen::Vector3d EarPoint(int side, double u, double v) {
  constexpr double kPi = std::numbers::pi;
  const double s = side < 0 ? -1.0 : 1.0;
  const double angle = 25.0 * kPi / 180.0;
  const Eigen::Vector3d out_back(s * std::sin(angle), 0, -std::cos(angle));
  const Eigen::Vector3d normal(s * std::cos(angle), 0, std::sin(angle));
  const double sin_u = std::sin(kPi * u);
  const Eigen::Vector3d root(s * 74.0, -20.0 + 60.0 * u, -22.0 - 4.0 * sin_u);
  const double width = 30.0 * (0.1 + 0.9 * std::pow(sin_u, 0.7)) * (0.9 + 0.2 * u);
  const double cup = -4.0 * sin_u * std::sin(kPi * v) + 3.0 * v * v * v;
  return root + v * width * out_back + cup * normal;
}

FaceModel BuildBfmLikeModel() {
  const std::vector<Eigen::Vector3d> rest = CanonicalRest();
  const std::vector<Triangle> tris = OpenMouthTriangles();
  const BaseLabels labels = CanonicalLabels(rest, tris);
  return Assemble("synthetic_bfm_like", rest, tris, labels.member, {});
}

FaceModel BuildGtModel() {
  const std::vector<Eigen::Vector3d> rest0 = CanonicalRest();
  const std::vector<Triangle> tris0 = OpenMouthTriangles();
  const BaseLabels labels = CanonicalLabels(rest0, tris0);
  std::vector<Eigen::Vector3d> rest1, rest2;
  std::vector<Triangle> tris1, tris2;
  std::vector<std::vector<uint32_t>> parents1, parents2;
  LoopSubdivide(rest0, tris0, &rest1, &tris1, &parents1);
  LoopSubdivide(rest1, tris1, &rest2, &tris2, &parents2);
  auto member = PropagateLabels(PropagateLabels(labels.member, parents1), parents2);
  const std::vector<uint32_t> ears = AppendEars(20, 10, &rest2, &tris2);
  for (auto& m : member) m.resize(rest2.size(), false);
  FaceModel model = Assemble("synthetic_gt", std::move(rest2), std::move(tris2), member, ears);
  model.topology.triangles = model.triangles;
  return model;
}

FaceModel BuildFlameLikeModel() {
  const std::vector<Eigen::Vector3d> rest0 = CanonicalRest();
  const std::vector<Triangle> tris0 = OpenMouthTriangles();
  const BaseLabels labels = CanonicalLabels(rest0, tris0);
  std::vector<Eigen::Vector3d> rest1;
  std::vector<Triangle> tris1;
  std::vector<std::vector<uint32_t>> parents1;
  LoopSubdivide(rest0, tris0, &rest1, &tris1, &parents1);
  auto member1 = PropagateLabels(labels.member, parents1);
  // 1-to-3 split at the centroids: a tessellation unlike the GT's (no vertex but the canonical
  // 468 is shared), on the same surface.
  std::vector<Eigen::Vector3d> rest = rest1;
  std::vector<Triangle> tris;
  std::vector<std::vector<uint32_t>> parents(rest1.size());
  for (uint32_t v = 0; v < rest1.size(); ++v) parents[v] = {v};
  for (const Triangle& t : tris1) {
    const uint32_t c = static_cast<uint32_t>(rest.size());
    rest.push_back((rest1[t[0]] + rest1[t[1]] + rest1[t[2]]) / 3.0);
    parents.push_back({t[0], t[1], t[2]});
    tris.push_back({t[0], t[1], c});
    tris.push_back({t[1], t[2], c});
    tris.push_back({t[2], t[0], c});
  }
  auto member = PropagateLabels(member1, parents);
  const std::vector<uint32_t> ears = AppendEars(14, 7, &rest, &tris);
  for (auto& m : member) m.resize(rest.size(), false);
  return Assemble("synthetic_flame_like", std::move(rest), std::move(tris), member, ears);
}

}  // namespace ssme::synthetic

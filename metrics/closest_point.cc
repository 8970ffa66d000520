#include "metrics/closest_point.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <stdexcept>

#include "core/error.h"

namespace ssme {

namespace {

constexpr uint32_t kNoTriangle = std::numeric_limits<uint32_t>::max();

// Closest point of segment AB to p, as weights (1 - t, t) of A and B.
double SegmentParameter(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 0)) return 0;
  return std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
}

TrianglePoint DegenerateTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d* v[3] = {&a, &b, &c};
  TrianglePoint best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 3; ++e) {
    const int i = e, j = (e + 1) % 3;
    const double t = SegmentParameter(p, *v[i], *v[j]);
    const Eigen::Vector3d q = (1 - t) * *v[i] + t * *v[j];
    const double d2 = (p - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best.point = q;
      best.bary.setZero();
      best.bary[i] = 1 - t;
      best.bary[j] += t;
      static constexpr TriangleRegion kEdges[3] = {TriangleRegion::kEdgeAB, TriangleRegion::kEdgeBC,
                                                   TriangleRegion::kEdgeCA};
      static constexpr TriangleRegion kVerts[3] = {
          TriangleRegion::kVertexA, TriangleRegion::kVertexB, TriangleRegion::kVertexC};
      best.region = t == 0 ? kVerts[i] : t == 1 ? kVerts[j] : kEdges[e];
    }
  }
  return best;
}

}  // namespace

TrianglePoint ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                     const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a;
  if (ab.cross(ac).squaredNorm() <= 1e-12 * ab.squaredNorm() * ac.squaredNorm()) {
    return DegenerateTriangle(p, a, b, c);
  }
  TrianglePoint r;
  // Ericson, Real-Time Collision Detection, 5.1.5 (ClosestPtPointTriangle).
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    r.point = a;
    r.bary = {1, 0, 0};
    r.region = TriangleRegion::kVertexA;
    return r;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    r.point = b;
    r.bary = {0, 1, 0};
    r.region = TriangleRegion::kVertexB;
    return r;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    r.point = a + v * ab;
    r.bary = {1 - v, v, 0};
    r.region = TriangleRegion::kEdgeAB;
    return r;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    r.point = c;
    r.bary = {0, 0, 1};
    r.region = TriangleRegion::kVertexC;
    return r;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    r.point = a + w * ac;
    r.bary = {1 - w, 0, w};
    r.region = TriangleRegion::kEdgeCA;
    return r;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    r.point = b + w * (c - b);
    r.bary = {0, 1 - w, w};
    r.region = TriangleRegion::kEdgeBC;
    return r;
  }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  r.point = a + v * ab + w * ac;
  r.bary = {1 - v - w, v, w};
  r.region = TriangleRegion::kFace;
  return r;
}

namespace {

struct VertexCloud {
  std::vector<Eigen::Vector3d> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t idx, size_t dim) const { return points[idx][dim]; }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, VertexCloud>,
                                        VertexCloud, 3, uint32_t>;

// One Embree device for the process: creating one per mesh would start a thread pool each time.
RTCDevice SharedDevice() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (d == nullptr) throw std::runtime_error("closest point: rtcNewDevice failed");
    return d;
  }();
  return device;
}

struct QueryState {
  // Per triangle (centroid, radius) of a sphere holding it: a cheap lower bound of the distance.
  const std::vector<Eigen::Vector4d>* spheres;
  const std::vector<Eigen::Vector3d>* vertices;
  const std::vector<Triangle>* triangles;
  const Eigen::Vector3d* corners;  // A, B, C of each triangle, contiguous (cache-friendly)
  Eigen::Vector3d p;
  double margin;  // absolute radius margin for float rounding of the BVH and the query point
  TrianglePoint best;
  double best_d2 = std::numeric_limits<double>::infinity();
  uint32_t best_triangle = kNoTriangle;

  // Tests triangle f; keeps the closer (ties: the smaller id). Returns the distance to f.
  double Visit(uint32_t f) {
    const Eigen::Vector3d* c = corners + 3 * size_t{f};
    const TrianglePoint q = ClosestPointOnTriangle(p, c[0], c[1], c[2]);
    const double d2 = (p - q.point).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && f < best_triangle)) {
      best_d2 = d2;
      best = q;
      best_triangle = f;
    }
    return std::sqrt(d2);
  }
  // A search radius that still contains every triangle at distance <= d in exact arithmetic.
  float Radius(double d) const { return static_cast<float>(d * (1 + 1e-5) + margin); }

  // QueryNear's collection: every triangle within `collect_radius` (exact), and the best.
  double collect_radius = -1;
  std::vector<uint32_t>* collected = nullptr;
};

bool CollectCallback(RTCPointQueryFunctionArguments* args) {
  QueryState* state = static_cast<QueryState*>(args->userPtr);
  const Eigen::Vector4d& s = (*state->spheres)[args->primID];
  const double lower = (state->p - s.head<3>()).norm() - s[3];
  if (lower > state->collect_radius * (1 + 1e-9)) return false;
  if (state->Visit(args->primID) <= state->collect_radius) {
    state->collected->push_back(args->primID);
  }
  return false;
}

bool PointQueryCallback(RTCPointQueryFunctionArguments* args) {
  QueryState* state = static_cast<QueryState*>(args->userPtr);
  const Eigen::Vector4d& s = (*state->spheres)[args->primID];
  const double lower = (state->p - s.head<3>()).norm() - s[3];
  // Strictly farther than the best: cannot win, not even a tie. The slack covers rounding.
  if (lower > 0 && lower * lower > state->best_d2 * (1 + 1e-9)) return false;
  state->Visit(args->primID);
  const float radius = state->Radius(std::sqrt(state->best_d2));
  if (radius < args->query->radius) {
    args->query->radius = radius;
    return true;
  }
  return false;
}

}  // namespace

struct ClosestPointIndex::Impl {
  RTCScene scene = nullptr;
  VertexCloud cloud;                   // the vertices used by a triangle
  std::vector<uint32_t> cloud_vertex;  // cloud index -> vertex id
  // The triangles around each vertex (CSR): vertex v's are ring[ring_begin[v] .. ring_begin[v+1]).
  std::vector<uint32_t> ring_begin, ring;
  std::vector<Eigen::Vector4d> spheres;
  std::vector<Eigen::Vector3d> corners;
  std::unique_ptr<KdTree> kdtree;
  double extent = 0;       // max |coordinate| of the vertices
  double near_margin = 0;  // QueryNear's radius slack: 1e-3 of the bounding-box diagonal

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

ClosestPointIndex::ClosestPointIndex(std::vector<Eigen::Vector3d> vertices,
                                     std::vector<Triangle> triangles)
    : vertices_(std::move(vertices)), triangles_(std::move(triangles)), impl_(new Impl) {
  if (triangles_.empty()) throw InputError("closest point: the mesh has no triangles");
  for (size_t i = 0; i < vertices_.size(); ++i) {
    if (!vertices_[i].allFinite()) {
      throw InputError(fmt::format("closest point: vertex {} is not finite", i));
    }
    impl_->extent = std::max(impl_->extent, vertices_[i].cwiseAbs().maxCoeff());
  }
  Eigen::Vector3d lo = vertices_[0], hi = vertices_[0];
  for (const Eigen::Vector3d& v : vertices_) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  impl_->near_margin = 1e-3 * (hi - lo).norm();
  std::vector<char> used(vertices_.size(), 0);
  for (size_t f = 0; f < triangles_.size(); ++f) {
    for (uint32_t v : triangles_[f]) {
      if (v >= vertices_.size()) {
        throw InputError(
            fmt::format("closest point: triangle {} uses vertex {} of {}", f, v, vertices_.size()));
      }
      used[v] = 1;
    }
  }
  for (size_t i = 0; i < vertices_.size(); ++i) {
    if (used[i]) {
      impl_->cloud.points.push_back(vertices_[i]);
      impl_->cloud_vertex.push_back(static_cast<uint32_t>(i));
    }
  }
  impl_->corners.resize(3 * triangles_.size());
  for (size_t f = 0; f < triangles_.size(); ++f) {
    for (int k = 0; k < 3; ++k) impl_->corners[3 * f + k] = vertices_[triangles_[f][k]];
  }
  impl_->spheres.resize(triangles_.size());
  for (size_t f = 0; f < triangles_.size(); ++f) {
    const Triangle& t = triangles_[f];
    const Eigen::Vector3d c = (vertices_[t[0]] + vertices_[t[1]] + vertices_[t[2]]) / 3;
    double r = 0;
    for (uint32_t v : t) r = std::max(r, (vertices_[v] - c).norm());
    impl_->spheres[f] << c, r * (1 + 1e-12);
  }
  impl_->ring_begin.assign(vertices_.size() + 1, 0);
  for (const Triangle& t : triangles_) {
    for (uint32_t v : t) ++impl_->ring_begin[v + 1];
  }
  for (size_t v = 0; v < vertices_.size(); ++v) impl_->ring_begin[v + 1] += impl_->ring_begin[v];
  impl_->ring.resize(3 * triangles_.size());
  {
    std::vector<uint32_t> fill(impl_->ring_begin.begin(), impl_->ring_begin.end() - 1);
    for (uint32_t f = 0; f < triangles_.size(); ++f) {
      for (uint32_t v : triangles_[f]) impl_->ring[fill[v]++] = f;
    }
  }
  impl_->kdtree =
      std::make_unique<KdTree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));

  RTCDevice device = SharedDevice();
  impl_->scene = rtcNewScene(device);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices_.size()));
  for (size_t i = 0; i < vertices_.size(); ++i) {
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(vertices_[i][k]);
  }
  uint32_t* ib = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), triangles_.size()));
  for (size_t f = 0; f < triangles_.size(); ++f) {
    for (int k = 0; k < 3; ++k) ib[3 * f + k] = triangles_[f][k];
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl_->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
    throw std::runtime_error("closest point: Embree failed to build the scene");
  }
}

ClosestPointIndex::~ClosestPointIndex() = default;

double ClosestPointIndex::SeedBound(const Eigen::Vector3d& p) const {
  uint32_t index = 0;
  double d2 = 0;
  impl_->kdtree->knnSearch(p.data(), 1, &index, &d2);
  // The distance to the nearest vertex bounds the distance to the surface; its triangles give a
  // much tighter bound (usually the answer), which keeps the BVH search local.
  double bound = std::sqrt(d2);
  const uint32_t v = impl_->cloud_vertex[index];
  for (uint32_t k = impl_->ring_begin[v]; k < impl_->ring_begin[v + 1]; ++k) {
    bound = std::min(bound, TriangleDistance(p, impl_->ring[k]));
  }
  return bound;
}

ClosestPoint ClosestPointIndex::Query(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) throw InputError("closest point: the query point is not finite");
  return QueryWithRadius(p, SeedBound(p));
}

ClosestPoint ClosestPointIndex::Query(const Eigen::Vector3d& p, uint32_t hint_triangle) const {
  const Triangle& t = triangles_.at(hint_triangle);
  const TrianglePoint q =
      ClosestPointOnTriangle(p, vertices_[t[0]], vertices_[t[1]], vertices_[t[2]]);
  return QueryWithRadius(p, (p - q.point).norm());
}

double ClosestPointIndex::TriangleDistance(const Eigen::Vector3d& p, uint32_t f) const {
  const Triangle& t = triangles_[f];
  return (p - ClosestPointOnTriangle(p, vertices_[t[0]], vertices_[t[1]], vertices_[t[2]]).point)
      .norm();
}

ClosestPoint ClosestPointIndex::QueryNear(const Eigen::Vector3d& p, NearCache* cache) const {
  if (!p.allFinite()) throw InputError("closest point: the query point is not finite");
  QueryState state;
  state.spheres = &impl_->spheres;
  state.corners = impl_->corners.data();
  state.vertices = &vertices_;
  state.triangles = &triangles_;
  state.p = p;
  state.margin = 1e-6 * (impl_->extent + p.cwiseAbs().maxCoeff());
  double upper_bound;
  bool hit = false;
  if (cache->radius >= 0) {
    upper_bound = state.Visit(cache->last);
    // The 1e-12 keeps the containment argument valid under the rounding of the distances.
    if ((p - cache->centre).norm() + upper_bound <= cache->radius * (1 - 1e-12)) {
      hit = true;
      for (uint32_t f : cache->triangles) {
        if (f == cache->last) continue;
        const Eigen::Vector4d& s = impl_->spheres[f];
        const double lower = (p - s.head<3>()).norm() - s[3];
        if (lower > 0 && lower * lower > state.best_d2 * (1 + 1e-9)) continue;
        state.Visit(f);
      }
    }
  } else {
    upper_bound = SeedBound(p);
  }
  if (!hit) {
    cache->centre = p;
    cache->radius = upper_bound + impl_->near_margin;
    cache->triangles.clear();
    state.collect_radius = cache->radius;
    state.collected = &cache->triangles;
    RTCPointQuery query;
    query.x = static_cast<float>(p.x());
    query.y = static_cast<float>(p.y());
    query.z = static_cast<float>(p.z());
    query.time = 0;
    query.radius = state.Radius(cache->radius);
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(impl_->scene, &query, &context, CollectCallback, &state);
    if (state.best_triangle == kNoTriangle ||
        state.best_d2 > upper_bound * upper_bound * (1 + 1e-9)) {
      // Not reached (the ball holds a triangle within upper_bound); never return a wrong answer.
      cache->radius = -1;
      return Query(p);
    }
  }
  cache->last = state.best_triangle;
  ClosestPoint result;
  result.point = state.best.point;
  result.triangle = state.best_triangle;
  result.bary = state.best.bary;
  result.distance = std::sqrt(state.best_d2);
  return result;
}

ClosestPoint ClosestPointIndex::QueryWithRadius(const Eigen::Vector3d& p,
                                                double upper_bound) const {
  QueryState state;
  state.spheres = &impl_->spheres;
  state.corners = impl_->corners.data();
  state.vertices = &vertices_;
  state.triangles = &triangles_;
  state.p = p;
  state.margin = 1e-6 * (impl_->extent + p.cwiseAbs().maxCoeff());
  if (!p.allFinite()) throw InputError("closest point: the query point is not finite");
  {
    RTCPointQuery query;
    query.x = static_cast<float>(p.x());
    query.y = static_cast<float>(p.y());
    query.z = static_cast<float>(p.z());
    query.time = 0;
    query.radius = state.Radius(upper_bound);
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(impl_->scene, &query, &context, PointQueryCallback, &state);
  }
  if (state.best_triangle == kNoTriangle) {
    // Not reached for a finite query (the radius bounds the distance); kept so that no input
    // can produce an unset answer.
    for (uint32_t f = 0; f < triangles_.size(); ++f) state.Visit(f);
  }
  ClosestPoint result;
  result.point = state.best.point;
  result.triangle = state.best_triangle;
  result.bary = state.best.bary;
  result.distance = std::sqrt(state.best_d2);
  return result;
}

}  // namespace ssme

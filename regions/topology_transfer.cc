#include "regions/topology_transfer.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <nanoflann.hpp>
#include <numeric>
#include <tuple>
#include <unordered_set>

#include "core/error.h"
#include "metrics/closest_point.h"

namespace ssme {
namespace {

using Vec3 = Eigen::Vector3d;

// ICP: the fraction of each direction's pairs kept (the closest ones), so that parts one mesh
// has and the other lacks (ears, a neck) do not drag the fit.
constexpr double kKeepFraction = 0.85;
// Automatic alignment: each start is screened by an ICP of kScreenSamples surface samples per
// mesh against the nearest of kScreenCloud samples of the other; the best kRefinedStarts are
// refined by an ICP of kRefineSamples samples against the exact surfaces.
constexpr size_t kScreenSamples = 300;
constexpr size_t kScreenCloud = 3000;
constexpr int kScreenIterations = 20;
constexpr size_t kRefineSamples = 1000;
constexpr int kRefineIterations = 40;
constexpr double kIcpTolerance = 1e-5;  // relative RMS decrease that ends an ICP
constexpr int kRefinedStarts = 3;
// The keypoints, when given, weigh as much as this fraction of the surface pairs in the ICP.
constexpr double kKeypointWeight = 0.2;
// A keypoint fit whose RMS residual exceeds this fraction of the target keypoints' RMS spread
// does not match the reference's layout (wrong ids or order).
constexpr double kMaxKeypointResidual = 0.25;

// NICP, in normalised coordinates (the aligned reference centred, RMS radius 1).
// Deformation graph nodes every this many reference edge lengths along the surface.
constexpr double kNodeSpacing = 2.5;
constexpr double kGamma = 1;                // weight of the translation part in the stiffness
constexpr double kTikhonov = 1e-4;          // pull of every transform towards the identity
constexpr double kMaxMatchDistance = 0.15;  // a correspondence's length at most
constexpr double kMinNormalCosine = 0.5;    // |cos| of the normals' angle; 60 degrees
// A match (vertex v -> target point u) must be mutual: u's own closest point on the deformed
// reference lies within kMutualFraction |u - v| + kMutualDistance reference edge lengths of v.
// A part of the reference that passes near the target without a counterpart there is then left
// unmatched, because another part of the reference is closer to u.
constexpr double kMutualFraction = 0.5;
constexpr double kMutualDistance = 0.25;
// A connected part of the reference (not the largest) with fewer of its vertices matched is
// absent from the target (the reference's ear flaps on a face without ears).
constexpr double kMinMatchedFraction = 0.5;
// Landmark weight per keypoint pair: this fraction of the vertex count at the first stiffness
// step, decreasing in proportion to the stiffness.
constexpr double kLandmarkWeight = 0.01;
// Labels: a deformed reference vertex this close to the target (in reference edge lengths) lies
// on it, and passes its regions to the target vertex of largest weight there.
constexpr double kOnSurface = 0.25;
// A target vertex whose closest point on the deformed reference lies on its boundary, farther
// than this many target edge lengths, is beyond the reference's extent (a neck, a scalp) and
// gets no region.
constexpr double kBeyondBoundary = 1.0;

// A checked double-precision copy of a mesh.
struct Surface {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;
};

Surface PrepareSurface(const TriangleMesh& mesh, const std::string& source) {
  if (mesh.triangles.empty()) {
    throw InputError(fmt::format("{}: the mesh has no triangles", source));
  }
  ValidateMesh(mesh, source);
  Surface s;
  s.vertices.reserve(mesh.vertices.size());
  for (const Eigen::Vector3f& v : mesh.vertices) s.vertices.push_back(v.cast<double>());
  s.triangles = mesh.triangles;
  double area = 0, longest = 0;
  Vec3 mean = Vec3::Zero();
  size_t used = 0;
  std::vector<char> is_used(s.vertices.size(), 0);
  for (const Triangle& t : s.triangles) {
    const Vec3 &a = s.vertices[t[0]], &b = s.vertices[t[1]], &c = s.vertices[t[2]];
    area += 0.5 * (b - a).cross(c - a).norm();
    longest = std::max({longest, (b - a).norm(), (c - b).norm(), (a - c).norm()});
    for (uint32_t v : t) is_used[v] = 1;
  }
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < s.vertices.size(); ++i) {
    if (is_used[i]) mean += s.vertices[i], ++used;
  }
  mean /= static_cast<double>(used);
  for (size_t i = 0; i < s.vertices.size(); ++i) {
    if (is_used[i]) covariance += (s.vertices[i] - mean) * (s.vertices[i] - mean).transpose();
  }
  const Eigen::Vector3d spread =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvalues().cwiseMax(0);
  // Collinear points have area 0 too; the area test alone would miss a mesh of a few tiny
  // triangles far apart, the spread test a flat sheet (which is fine).
  if (!(area > 1e-12 * longest * longest) || spread[1] < 1e-12 * spread[2]) {
    throw InputError(fmt::format(
        "{}: degenerate mesh: its {} triangles have no area (total {:.6g}) or its vertices lie on "
        "a line",
        source, s.triangles.size(), area));
  }
  return s;
}

// Unique undirected edges (a < b), sorted, and how many triangles use each.
struct Edges {
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  std::vector<int> uses;
};

Edges CollectEdges(const std::vector<Triangle>& triangles) {
  std::vector<std::pair<uint32_t, uint32_t>> all;
  all.reserve(3 * triangles.size());
  for (const Triangle& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a != b) all.push_back(std::minmax(a, b));
    }
  }
  std::sort(all.begin(), all.end());
  Edges e;
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j] == all[i]) ++j;
    e.edges.push_back(all[i]);
    e.uses.push_back(static_cast<int>(j - i));
    i = j;
  }
  return e;
}

double MedianEdgeLength(const std::vector<Vec3>& vertices, const Edges& edges) {
  std::vector<double> lengths;
  lengths.reserve(edges.edges.size());
  for (const auto& [a, b] : edges.edges) lengths.push_back((vertices[a] - vertices[b]).norm());
  if (lengths.empty()) return 0;
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  return lengths[lengths.size() / 2];
}

// Boundary edges (used by one triangle) and their vertices: a closest point on them lies
// outside the surface's extent (Amberg et al.'s boundary test).
class Boundary {
 public:
  Boundary(size_t num_vertices, const Edges& edges) : vertex_(num_vertices, 0) {
    for (size_t i = 0; i < edges.edges.size(); ++i) {
      if (edges.uses[i] != 1) continue;
      const auto [a, b] = edges.edges[i];
      edges_.insert(Key(a, b));
      vertex_[a] = vertex_[b] = 1;
    }
  }
  // Whether the closest point (triangle t, barycentrics b) lies on a boundary edge or vertex.
  bool Contains(const Triangle& t, const Vec3& b) const {
    int zeros = 0, zero = -1, one = -1;
    for (int k = 0; k < 3; ++k) {
      if (b[k] <= 1e-12) ++zeros, zero = k;
      if (b[k] >= 1 - 1e-12) one = k;
    }
    if (one >= 0) return vertex_[t[one]] != 0;
    if (zeros == 1) return edges_.count(Key(t[(zero + 1) % 3], t[(zero + 2) % 3])) != 0;
    return false;
  }
  // Whether the triangle has a vertex on the boundary.
  bool Touches(const Triangle& t) const { return vertex_[t[0]] || vertex_[t[1]] || vertex_[t[2]]; }

 private:
  static uint64_t Key(uint32_t a, uint32_t b) {
    if (a > b) std::swap(a, b);
    return (uint64_t{a} << 32) | b;
  }
  std::unordered_set<uint64_t> edges_;
  std::vector<char> vertex_;
};

// SplitMix64: a portable, seeded sequence (the samples must not depend on the standard library).
class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}
  double Uniform() {  // [0, 1)
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }

 private:
  uint64_t state_;
};

// `count` points spread over the surface in proportion to area (stratified over the cumulative
// area), independent of the vertex density.
std::vector<Vec3> SampleSurface(const Surface& s, size_t count, uint64_t seed,
                                std::vector<uint32_t>* triangles = nullptr) {
  std::vector<double> cumulative(s.triangles.size());
  double total = 0;
  for (size_t f = 0; f < s.triangles.size(); ++f) {
    const Triangle& t = s.triangles[f];
    total +=
        0.5 *
        (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]).norm();
    cumulative[f] = total;
  }
  Random random(seed);
  std::vector<Vec3> samples;
  samples.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    const double at = (static_cast<double>(i) + random.Uniform()) / count * total;
    const size_t f = std::min<size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), at) - cumulative.begin(),
        s.triangles.size() - 1);
    double u = random.Uniform(), v = random.Uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Triangle& t = s.triangles[f];
    samples.push_back(s.vertices[t[0]] + u * (s.vertices[t[1]] - s.vertices[t[0]]) +
                      v * (s.vertices[t[2]] - s.vertices[t[0]]));
    if (triangles) triangles->push_back(static_cast<uint32_t>(f));
  }
  return samples;
}

struct Frame {
  Vec3 mean;
  Eigen::Matrix3d axes;  // columns: principal axes, descending variance, det +1
  double variance = 0;   // mean squared distance from the mean
};

Frame PrincipalFrame(const std::vector<Vec3>& points) {
  Frame f;
  f.mean = Vec3::Zero();
  for (const Vec3& p : points) f.mean += p;
  f.mean /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vec3& p : points) covariance += (p - f.mean) * (p - f.mean).transpose();
  covariance /= static_cast<double>(points.size());
  f.variance = covariance.trace();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
  f.axes = eig.eigenvectors().rowwise().reverse();
  if (f.axes.determinant() < 0) f.axes.col(2) *= -1;
  return f;
}

// The 24 rotations of the cube: signed permutation matrices of determinant +1.
std::vector<Eigen::Matrix3d> CubeRotations() {
  std::vector<Eigen::Matrix3d> out;
  std::array<int, 3> perm = {0, 1, 2};
  do {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) m(r, perm[r]) = (signs >> r & 1) ? -1 : 1;
      if (m.determinant() > 0) out.push_back(m);
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return out;
}

// The nearest of a set of points (nanoflann KD-tree): the closest points of the screening ICP,
// where many starts are far off and an exact surface query would search widely.
class NearestSample {
 public:
  // `on_boundary[i]`: sample i lies on a triangle touching the surface's boundary.
  NearestSample(std::vector<Vec3> points, std::vector<char> on_boundary)
      : cloud_{std::move(points)}, on_boundary_(std::move(on_boundary)) {
    tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
  // The tree refers to the points: neither copied nor moved.
  NearestSample(const NearestSample&) = delete;
  NearestSample& operator=(const NearestSample&) = delete;
  // The nearest sample, and whether it is on the boundary.
  std::pair<Vec3, bool> Query(const Vec3& p) const {
    uint32_t index = 0;
    double d2 = 0;
    tree_->knnSearch(p.data(), 1, &index, &d2);
    return {cloud_.points[index], on_boundary_[index] != 0};
  }

 private:
  struct Cloud {
    std::vector<Vec3> points;
    size_t kdtree_get_point_count() const { return points.size(); }
    double kdtree_get_pt(size_t i, size_t dim) const { return points[i][dim]; }
    template <class Bbox>
    bool kdtree_get_bbox(Bbox&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>,
                                                   Cloud, 3, uint32_t>;
  Cloud cloud_;
  std::vector<char> on_boundary_;
  std::unique_ptr<Tree> tree_;
};

NearestSample SampleCloud(const Surface& s, const Boundary& boundary, size_t count, uint64_t seed) {
  std::vector<uint32_t> triangles;
  std::vector<Vec3> points = SampleSurface(s, count, seed, &triangles);
  std::vector<char> flags;
  for (uint32_t f : triangles) flags.push_back(boundary.Touches(s.triangles[f]));
  return NearestSample(std::move(points), std::move(flags));
}

// The data of a symmetric similarity ICP: the reference (its own frame) and the target, each
// with closest points (exact on the surface, or the nearest of dense samples) and query samples;
// optionally point pairs held fixed (the keypoints).
struct IcpProblem {
  const ClosestPointIndex* reference = nullptr;
  const ClosestPointIndex* target = nullptr;
  const NearestSample* reference_cloud = nullptr;  // used instead of `reference` when set
  const NearestSample* target_cloud = nullptr;
  // A pair whose closest point lies on the other surface's boundary is dropped: that point is
  // beyond the other surface's extent (a neck the reference lacks, ears the target lacks).
  const Boundary* reference_boundary = nullptr;
  const Boundary* target_boundary = nullptr;
  std::vector<Vec3> reference_samples, target_samples;
  std::vector<Vec3> held_reference, held_target;
  int held_repeat = 0;
};

struct IcpOutcome {
  Sim3d transform;
  double rms = std::numeric_limits<double>::infinity();
  int iterations = 0;
};

// A pair of the ICP: a reference point (reference frame), its partner on the target (target
// frame), the unit normal there (target frame; zero where unknown) and their squared distance.
struct IcpPair {
  Vec3 reference, target, normal;
  double d2 = 0;
  bool on_boundary = false;
};

// Keeps the kKeepFraction closest of `pairs` not on a boundary (of all of them, if fewer than
// a tenth are not; appended to `kept`); returns their squared sum.
double Trim(std::vector<IcpPair> pairs, std::vector<IcpPair>* kept) {
  const size_t inside =
      std::count_if(pairs.begin(), pairs.end(), [](const IcpPair& p) { return !p.on_boundary; });
  if (inside >= pairs.size() / 10 && inside > 0) {
    pairs.erase(
        std::remove_if(pairs.begin(), pairs.end(), [](const IcpPair& p) { return p.on_boundary; }),
        pairs.end());
  }
  std::vector<double> sorted;
  sorted.reserve(pairs.size());
  for (const IcpPair& p : pairs) sorted.push_back(p.d2);
  const size_t k = std::max<size_t>(1, static_cast<size_t>(kKeepFraction * sorted.size()));
  std::nth_element(sorted.begin(), sorted.begin() + (k - 1), sorted.end());
  const double threshold = sorted[k - 1];
  double sum = 0;
  size_t taken = 0;
  for (size_t i = 0; i < pairs.size() && taken < k; ++i) {
    if (pairs[i].d2 > threshold) continue;
    sum += pairs[i].d2;
    ++taken;
    kept->push_back(pairs[i]);
  }
  return sum;
}

Vec3 UnitNormal(const std::vector<Vec3>& v, const Triangle& t) {
  const Vec3 n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

// Pairs at T in both directions (reference sample -> closest target point; target sample ->
// closest reference point), trimmed; returns the RMS of the kept distances (target units).
double IcpPairs(const IcpProblem& p, const Sim3d& T, bool parallel, std::vector<IcpPair>* kept) {
  const size_t nr = p.reference_samples.size(), nt = p.target_samples.size();
  std::vector<IcpPair> a(nr), b(nt);
  const Sim3d inverse = T.Inverse();
#pragma omp parallel for schedule(static) if (parallel)
  for (size_t i = 0; i < nr; ++i) {
    const Vec3 x = T * p.reference_samples[i];
    a[i].reference = p.reference_samples[i];
    if (p.target_cloud) {
      std::tie(a[i].target, a[i].on_boundary) = p.target_cloud->Query(x);
      a[i].normal.setZero();
    } else {
      const ClosestPoint q = p.target->Query(x);
      const Triangle& t = p.target->Triangles()[q.triangle];
      a[i].target = q.point;
      a[i].normal = UnitNormal(p.target->Vertices(), t);
      a[i].on_boundary = p.target_boundary && p.target_boundary->Contains(t, q.bary);
    }
    a[i].d2 = (x - a[i].target).squaredNorm();
  }
#pragma omp parallel for schedule(static) if (parallel)
  for (size_t i = 0; i < nt; ++i) {
    const Vec3 y = inverse * p.target_samples[i];
    b[i].target = p.target_samples[i];
    if (p.reference_cloud) {
      std::tie(b[i].reference, b[i].on_boundary) = p.reference_cloud->Query(y);
      b[i].normal.setZero();
    } else {
      const ClosestPoint q = p.reference->Query(y);
      const Triangle& t = p.reference->Triangles()[q.triangle];
      b[i].reference = q.point;
      b[i].normal = T.rotation * UnitNormal(p.reference->Vertices(), t);
      b[i].on_boundary = p.reference_boundary && p.reference_boundary->Contains(t, q.bary);
    }
    b[i].d2 = (T * b[i].reference - b[i].target).squaredNorm();
  }
  kept->clear();
  double sum = Trim(a, kept);
  sum += Trim(b, kept);
  return std::sqrt(sum / static_cast<double>(kept->size()));
}

// One Gauss-Newton step of the point-to-plane similarity fit: the update
// D(x) = (1 + sigma) (I + [omega]x) (x - c) + c + tau (c the centroid of the transformed points)
// minimising sum (n . (D(T r) - t))^2 over the pairs with a normal, plus the held pairs
// point-to-point (weight `held_weight` each); returns D o T.
Sim3d PointToPlaneStep(const std::vector<IcpPair>& pairs, const IcpProblem& p, double held_weight,
                       const Sim3d& T) {
  Vec3 c = Vec3::Zero();
  for (const IcpPair& q : pairs) c += T * q.reference;
  c /= static_cast<double>(pairs.size());
  Eigen::Matrix<double, 7, 7> A = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
  auto add = [&](const Vec3& x, const Vec3& y, const Vec3& n, double w) {
    const Vec3 a = x - c;
    Eigen::Matrix<double, 7, 1> j;
    j << n.dot(a), a.cross(n), n;
    const double r = n.dot(x - y);
    A += w * j * j.transpose();
    g += w * j * r;
  };
  for (const IcpPair& q : pairs) {
    if (!q.normal.isZero()) add(T * q.reference, q.target, q.normal, 1.0);
  }
  for (size_t k = 0; k < p.held_reference.size(); ++k) {
    for (int axis = 0; axis < 3; ++axis) {
      add(T * p.held_reference[k], p.held_target[k], Vec3::Unit(axis), held_weight);
    }
  }
  A.diagonal() += Eigen::Matrix<double, 7, 1>::Constant(1e-12 * A.trace() + 1e-300);
  const Eigen::Matrix<double, 7, 1> delta = -A.ldlt().solve(g);
  if (!delta.allFinite()) return T;
  Sim3d D;
  D.scale = std::max(0.5, 1 + delta[0]);
  const Vec3 omega = delta.segment<3>(1);
  const double angle = omega.norm();
  D.rotation = angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix()
                         : Eigen::Matrix3d::Identity();
  D.translation = c + delta.segment<3>(4) - D.scale * (D.rotation * c);
  return D * T;
}

// The ICP: point-to-point (Umeyama on the pairs) when the closest points are samples, else
// point-to-plane; ends when the trimmed RMS falls by less than kIcpTolerance of itself.
IcpOutcome RunIcp(const IcpProblem& p, const Sim3d& start, int max_iterations, bool parallel) {
  IcpOutcome best;
  Sim3d T = start;
  std::vector<IcpPair> pairs;
  std::vector<Vec3> src, tgt;
  const bool point_to_plane = !p.target_cloud && !p.reference_cloud;
  double previous = std::numeric_limits<double>::infinity();
  for (int it = 0; it <= max_iterations; ++it) {
    const double rms = IcpPairs(p, T, parallel, &pairs);
    if (rms < best.rms) best = {T, rms, it};
    if (it == max_iterations || (it > 0 && !(rms < previous - kIcpTolerance * previous))) break;
    previous = rms;
    if (point_to_plane) {
      T = PointToPlaneStep(pairs, p, p.held_repeat, T);
      continue;
    }
    src.clear();
    tgt.clear();
    for (const IcpPair& q : pairs) src.push_back(q.reference), tgt.push_back(q.target);
    for (int r = 0; r < p.held_repeat; ++r) {
      src.insert(src.end(), p.held_reference.begin(), p.held_reference.end());
      tgt.insert(tgt.end(), p.held_target.begin(), p.held_target.end());
    }
    T = EstimateSimilarity(src, tgt, /*with_scale=*/true, "alignment ICP").target_from_source;
  }
  return best;
}

std::vector<Vec3> Transformed(const Sim3d& T, const std::vector<Vec3>& points) {
  std::vector<Vec3> out;
  out.reserve(points.size());
  for (const Vec3& p : points) out.push_back(T * p);
  return out;
}

// Per-vertex normals (area-weighted sums of the triangle normals), unit or zero.
std::vector<Vec3> VertexNormals(const std::vector<Vec3>& vertices,
                                const std::vector<Triangle>& triangles) {
  std::vector<Vec3> normals(vertices.size(), Vec3::Zero());
  for (const Triangle& t : triangles) {
    const Vec3 n = (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    for (uint32_t v : t) normals[v] += n;
  }
  for (Vec3& n : normals) {
    const double len = n.norm();
    n = len > 0 ? Vec3(n / len) : Vec3::Zero();
  }
  return normals;
}

std::vector<Vec3> TriangleNormals(const std::vector<Vec3>& vertices,
                                  const std::vector<Triangle>& triangles) {
  std::vector<Vec3> normals;
  normals.reserve(triangles.size());
  for (const Triangle& t : triangles) {
    const Vec3 n = (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    const double len = n.norm();
    normals.push_back(len > 0 ? Vec3(n / len) : Vec3::Zero());
  }
  return normals;
}

// The RMS surface distance between two indexed meshes, over their vertices in both directions,
// trimmed as the ICP's pairs (Trim: boundary pairs dropped, the closest kKeepFraction kept).
double SymmetricRms(const ClosestPointIndex& a, const ClosestPointIndex& b) {
  auto distances = [](const ClosestPointIndex& from, const ClosestPointIndex& to) {
    const Boundary boundary(to.Vertices().size(), CollectEdges(to.Triangles()));
    std::vector<IcpPair> pairs(from.Vertices().size());
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < pairs.size(); ++i) {
      const ClosestPoint q = to.Query(from.Vertices()[i]);
      pairs[i].d2 = q.distance * q.distance;
      pairs[i].on_boundary = boundary.Contains(to.Triangles()[q.triangle], q.bary);
    }
    return pairs;
  };
  std::vector<IcpPair> kept;
  const double sum = Trim(distances(a, b), &kept) + Trim(distances(b, a), &kept);
  return std::sqrt(sum / static_cast<double>(kept.size()));
}

// Mesh edges as adjacency lists with lengths (compressed rows).
struct Graph {
  std::vector<uint32_t> offset, neighbour;
  std::vector<double> length;
};

Graph BuildGraph(const std::vector<Vec3>& vertices, const Edges& edges) {
  Graph g;
  g.offset.assign(vertices.size() + 1, 0);
  for (const auto& [a, b] : edges.edges) ++g.offset[a + 1], ++g.offset[b + 1];
  for (size_t i = 0; i < vertices.size(); ++i) g.offset[i + 1] += g.offset[i];
  g.neighbour.resize(g.offset.back());
  g.length.resize(g.offset.back());
  std::vector<uint32_t> fill(g.offset.begin(), g.offset.end() - 1);
  for (const auto& [a, b] : edges.edges) {
    const double len = (vertices[a] - vertices[b]).norm();
    g.neighbour[fill[a]] = b, g.length[fill[a]++] = len;
    g.neighbour[fill[b]] = a, g.length[fill[b]++] = len;
  }
  return g;
}

// Dijkstra over the mesh edges from one vertex, up to a path length; reusable without clearing.
class BoundedDijkstra {
 public:
  explicit BoundedDijkstra(size_t n) : distance_(n, 0), stamp_(n, 0) {}
  // Calls visit(vertex, distance) once per vertex within `radius`, nearest first.
  template <typename Visit>
  void Run(const Graph& g, uint32_t source, double radius, Visit visit) {
    ++run_;
    using Entry = std::pair<double, uint32_t>;
    std::vector<Entry>& heap = heap_;
    heap.clear();
    heap.push_back({0.0, source});
    distance_[source] = 0;
    stamp_[source] = run_;
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<>());
      const auto [d, v] = heap.back();
      heap.pop_back();
      if (d > distance_[v]) continue;
      visit(v, d);
      for (uint32_t e = g.offset[v]; e < g.offset[v + 1]; ++e) {
        const uint32_t u = g.neighbour[e];
        const double du = d + g.length[e];
        if (du > radius || (stamp_[u] == run_ && du >= distance_[u])) continue;
        stamp_[u] = run_;
        distance_[u] = du;
        heap.push_back({du, u});
        std::push_heap(heap.begin(), heap.end(), std::greater<>());
      }
    }
  }

 private:
  std::vector<double> distance_;
  std::vector<uint32_t> stamp_;
  uint32_t run_ = 0;
  std::vector<std::pair<double, uint32_t>> heap_;
};

// An embedded deformation graph (Sumner, Schmid, Pauly, SIGGRAPH 2007) on the reference: nodes
// every `spacing` along the surface (greedy in vertex order, geodesic cover), each vertex moved
// by its kInfluence geodesically nearest nodes within 2 spacings, weights (1 - d / d_max)^2
// normalised (d_max: the next node's distance). Geodesic, not Euclidean, so that the lips and
// eyelids, close in space, move apart freely. Vertices in no triangle are not deformed.
constexpr int kInfluence = 4;
struct DeformationGraph {
  std::vector<uint32_t> nodes;  // reference vertex ids
  std::vector<std::array<uint32_t, kInfluence>> node;
  std::vector<std::array<double, kInfluence>> weight;
  std::vector<int> count;
  std::vector<std::pair<uint32_t, uint32_t>> edges;  // node pairs moving a common vertex
};

DeformationGraph BuildDeformationGraph(const std::vector<Vec3>& vertices, const Edges& edges,
                                       double spacing) {
  const size_t n = vertices.size();
  const Graph g = BuildGraph(vertices, edges);
  DeformationGraph dg;
  std::vector<char> covered(n, 0);
  BoundedDijkstra dijkstra(n);
  for (uint32_t v = 0; v < n; ++v) {
    if (covered[v] || g.offset[v] == g.offset[v + 1]) continue;
    dg.nodes.push_back(v);
    dijkstra.Run(g, v, spacing, [&](uint32_t u, double) { covered[u] = 1; });
  }
  std::vector<std::vector<std::pair<double, uint32_t>>> near(n);
  for (uint32_t a = 0; a < dg.nodes.size(); ++a) {
    dijkstra.Run(g, dg.nodes[a], 2 * spacing, [&](uint32_t u, double d) {
      near[u].push_back({d, a});
    });
  }
  dg.node.resize(n);
  dg.weight.resize(n);
  dg.count.assign(n, 0);
  std::vector<uint64_t> pairs;
  for (size_t v = 0; v < n; ++v) {
    std::vector<std::pair<double, uint32_t>>& list = near[v];
    if (list.empty()) continue;
    std::sort(list.begin(), list.end());
    const int k = std::min<int>(kInfluence, static_cast<int>(list.size()));
    const double d_max = static_cast<int>(list.size()) > k ? list[k].first : 2 * spacing;
    double sum = 0;
    for (int j = 0; j < k; ++j) {
      dg.node[v][j] = list[j].second;
      dg.weight[v][j] = std::pow(std::max(0.0, 1 - list[j].first / d_max), 2);
      sum += dg.weight[v][j];
    }
    if (!(sum > 0)) {
      for (int j = 0; j < k; ++j) dg.weight[v][j] = 1;
      sum = k;
    }
    for (int j = 0; j < k; ++j) dg.weight[v][j] /= sum;
    dg.count[v] = k;
    for (int a = 0; a < k; ++a) {
      for (int b = a + 1; b < k; ++b) {
        const auto [lo, hi] = std::minmax(dg.node[v][a], dg.node[v][b]);
        pairs.push_back((uint64_t{lo} << 32) | hi);
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (uint64_t p : pairs)
    dg.edges.push_back({static_cast<uint32_t>(p >> 32), static_cast<uint32_t>(p & 0xFFFFFFFFu)});
  return dg;
}

// Connected components (by shared triangle vertices) of the vertices; isolated vertices are
// components of their own. Component ids in order of first vertex.
std::vector<uint32_t> Components(size_t n, const std::vector<Triangle>& triangles) {
  std::vector<uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const Triangle& t : triangles) {
    for (int k = 1; k < 3; ++k) {
      const uint32_t a = find(t[0]), b = find(t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<uint32_t> id(n, UINT32_MAX), out(n);
  uint32_t next = 0;
  for (size_t v = 0; v < n; ++v) {
    const uint32_t root = find(static_cast<uint32_t>(v));
    if (id[root] == UINT32_MAX) id[root] = next++;
    out[v] = id[root];
  }
  return out;
}
}  // namespace

double VertexSetIoU(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  std::vector<uint32_t> sa = a, sb = b;
  std::sort(sa.begin(), sa.end());
  sa.erase(std::unique(sa.begin(), sa.end()), sa.end());
  std::sort(sb.begin(), sb.end());
  sb.erase(std::unique(sb.begin(), sb.end()), sb.end());
  std::vector<uint32_t> common;
  std::set_intersection(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(common));
  const size_t united = sa.size() + sb.size() - common.size();
  return united == 0 ? 1.0 : static_cast<double>(common.size()) / static_cast<double>(united);
}

SurfaceAlignment AlignAutomatically(const TriangleMesh& reference, const TriangleMesh& target,
                                    const std::string& source) {
  const Surface ref = PrepareSurface(reference, "reference");
  const Surface tgt = PrepareSurface(target, source);
  const ClosestPointIndex ref_index(ref.vertices, ref.triangles);
  const ClosestPointIndex tgt_index(tgt.vertices, tgt.triangles);

  const Boundary ref_boundary(ref.vertices.size(), CollectEdges(ref.triangles));
  const Boundary tgt_boundary(tgt.vertices.size(), CollectEdges(tgt.triangles));
  const NearestSample ref_cloud = SampleCloud(ref, ref_boundary, kScreenCloud, 5);
  const NearestSample tgt_cloud = SampleCloud(tgt, tgt_boundary, kScreenCloud, 6);
  IcpProblem screen, refine;
  screen.reference_cloud = &ref_cloud;
  screen.target_cloud = &tgt_cloud;
  refine.reference = &ref_index;
  refine.target = &tgt_index;
  refine.reference_boundary = &ref_boundary;
  refine.target_boundary = &tgt_boundary;
  screen.reference_samples = SampleSurface(ref, kScreenSamples, 1);
  screen.target_samples = SampleSurface(tgt, kScreenSamples, 2);
  refine.reference_samples = SampleSurface(ref, kRefineSamples, 3);
  refine.target_samples = SampleSurface(tgt, kRefineSamples, 4);

  const Frame fr = PrincipalFrame(refine.reference_samples);
  const Frame ft = PrincipalFrame(refine.target_samples);
  const double scale = std::sqrt(ft.variance / fr.variance);
  std::vector<Sim3d> starts;
  for (const Eigen::Matrix3d& g : CubeRotations()) {
    for (const Eigen::Matrix3d& rotation :
         {Eigen::Matrix3d(ft.axes * g * fr.axes.transpose()), Eigen::Matrix3d(g)}) {
      Sim3d s;
      s.scale = scale;
      s.rotation = rotation;
      s.translation = ft.mean - scale * (rotation * fr.mean);
      starts.push_back(s);
    }
  }

  std::vector<IcpOutcome> screened(starts.size());
#pragma omp parallel for schedule(dynamic)
  for (size_t i = 0; i < starts.size(); ++i) {
    try {
      screened[i] = RunIcp(screen, starts[i], kScreenIterations, /*parallel=*/false);
    } catch (const InputError&) {
      // A start that collapses the fit (degenerate pairs) loses.
    }
  }
  std::vector<size_t> order(starts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return screened[a].rms < screened[b].rms; });

  SurfaceAlignment result;
  result.starts = static_cast<int>(starts.size());
  IcpOutcome best;
  for (int k = 0; k < kRefinedStarts && k < static_cast<int>(order.size()); ++k) {
    const IcpOutcome& s = screened[order[k]];
    if (!std::isfinite(s.rms)) break;
    IcpOutcome refined;
    try {
      refined = RunIcp(refine, s.transform, kRefineIterations, /*parallel=*/true);
    } catch (const InputError&) {
      continue;
    }
    refined.iterations += s.iterations;
    if (refined.rms < best.rms) best = refined;
  }
  if (!std::isfinite(best.rms)) {
    throw InputError(
        fmt::format("{}: the automatic alignment found no fit of the reference "
                    "(every start degenerated); give --keypoints",
                    source));
  }
  result.target_from_reference = best.transform;
  result.rms = best.rms;
  result.iterations = best.iterations;
  return result;
}

SurfaceAlignment AlignByKeypoints(const TriangleMesh& reference, const TriangleMesh& target,
                                  const std::vector<Eigen::Vector3d>& reference_points,
                                  const std::vector<Eigen::Vector3d>& target_points,
                                  const std::string& source) {
  const Surface ref = PrepareSurface(reference, "reference");
  const Surface tgt = PrepareSurface(target, source);
  const std::string context = fmt::format("{}: keypoint alignment", source);
  const char* now_order =
      "are they the 7 NoW keypoints in NoW order (right-eye outer, right-eye inner, left-eye "
      "inner, left-eye outer, subnasale, right mouth corner, left mouth corner; the subject's "
      "right)?";
  AlignmentFit fit;
  try {
    fit = EstimateSimilarity(reference_points, target_points, true, context);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}; {}", e.what(), now_order));
  }
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : target_points) mean += p;
  mean /= static_cast<double>(target_points.size());
  double spread = 0;
  for (const Vec3& p : target_points) spread += (p - mean).squaredNorm();
  spread = std::sqrt(spread / static_cast<double>(target_points.size()));
  const double residual = std::sqrt(std::max(0.0, fit.mean_squared_residual));
  if (residual > kMaxKeypointResidual * spread) {
    throw InputError(fmt::format(
        "{}: the keypoints do not match the reference's layout (RMS residual {:.4g} of a spread "
        "of {:.4g} after the similarity fit): {}",
        context, residual, spread, now_order));
  }
  const ClosestPointIndex ref_index(ref.vertices, ref.triangles);
  const ClosestPointIndex tgt_index(tgt.vertices, tgt.triangles);
  const Boundary ref_boundary(ref.vertices.size(), CollectEdges(ref.triangles));
  const Boundary tgt_boundary(tgt.vertices.size(), CollectEdges(tgt.triangles));
  IcpProblem problem;
  problem.reference = &ref_index;
  problem.target = &tgt_index;
  problem.reference_boundary = &ref_boundary;
  problem.target_boundary = &tgt_boundary;
  problem.reference_samples = SampleSurface(ref, kRefineSamples, 3);
  problem.target_samples = SampleSurface(tgt, kRefineSamples, 4);
  problem.held_reference = reference_points;
  problem.held_target = target_points;
  const double surface_pairs = 2 * kKeepFraction * kRefineSamples;
  problem.held_repeat = std::max(
      1, static_cast<int>(std::lround(kKeypointWeight * surface_pairs / target_points.size())));
  const IcpOutcome outcome =
      RunIcp(problem, fit.target_from_source, kRefineIterations, /*parallel=*/true);
  SurfaceAlignment result;
  result.target_from_reference = outcome.transform;
  result.rms = outcome.rms;
  result.iterations = outcome.iterations;
  result.starts = 1;
  return result;
}

NicpResult RegisterNonRigid(const std::vector<Eigen::Vector3d>& reference_vertices,
                            const std::vector<Triangle>& reference_triangles,
                            const TriangleMesh& target, const std::vector<SurfacePoint>& landmarks,
                            const std::vector<Eigen::Vector3d>& landmark_targets,
                            const TransferOptions& options) {
  const size_t n = reference_vertices.size();
  NicpResult result;
  result.vertices = reference_vertices;
  Surface tgt = PrepareSurface(target, "target");

  // Normalised coordinates: the reference centred with RMS radius 1.
  Vec3 centre = Vec3::Zero();
  for (const Vec3& v : reference_vertices) centre += v;
  centre /= static_cast<double>(n);
  double radius = 0;
  for (const Vec3& v : reference_vertices) radius += (v - centre).squaredNorm();
  radius = std::sqrt(radius / static_cast<double>(n));
  if (!(radius > 0)) throw InputError("reference: degenerate mesh (all vertices coincide)");
  std::vector<Vec3> rest(n);
  for (size_t i = 0; i < n; ++i) rest[i] = (reference_vertices[i] - centre) / radius;
  for (Vec3& v : tgt.vertices) v = (v - centre) / radius;
  const ClosestPointIndex tgt_index(tgt.vertices, tgt.triangles);
  const Boundary tgt_boundary(tgt.vertices.size(), CollectEdges(tgt.triangles));
  const std::vector<Vec3> tgt_normals = TriangleNormals(tgt.vertices, tgt.triangles);
  const bool use_landmarks = !landmarks.empty() && landmarks.size() == landmark_targets.size();
  std::vector<Vec3> lm_targets;
  for (const Vec3& p : landmark_targets) lm_targets.push_back((p - centre) / radius);

  const Edges ref_edges = CollectEdges(reference_triangles);
  const DeformationGraph graph =
      BuildDeformationGraph(rest, ref_edges, kNodeSpacing * MedianEdgeLength(rest, ref_edges));
  const size_t num_nodes = graph.nodes.size();
  result.nodes = static_cast<int>(num_nodes);

  // The rows of the deformation: vertex i moves to sum_k weight_k X_{node_k}^T [v_i; 1]; a
  // landmark (a surface point) to the barycentric sum of its vertices' rows.
  struct Row {
    std::vector<uint32_t> node;
    std::vector<Eigen::Vector4d> coefficient;  // of X_node^T
  };
  auto vertex_row = [&](uint32_t v, double scale, Row* row) {
    const Eigen::Vector4d h(rest[v].x(), rest[v].y(), rest[v].z(), 1);
    for (int k = 0; k < graph.count[v]; ++k) {
      row->node.push_back(graph.node[v][k]);
      row->coefficient.push_back(scale * graph.weight[v][k] * h);
    }
  };
  std::vector<Row> rows(n), landmark_rows;
  for (uint32_t v = 0; v < n; ++v) vertex_row(v, 1.0, &rows[v]);
  if (use_landmarks) {
    for (const SurfacePoint& p : landmarks) {
      Row row;
      for (int c = 0; c < 3; ++c) {
        if (p.bary[c] != 0) vertex_row(p.vertices[c], p.bary[c], &row);
      }
      landmark_rows.push_back(std::move(row));
    }
  }

  // The sparsity pattern of the normal equations: a 4x4 block per node pair that shares a row
  // or a stiffness edge, fixed over the solves (so the symbolic factorisation is done once).
  std::vector<uint64_t> block_keys;
  auto key = [](uint32_t a, uint32_t b) { return (uint64_t{a} << 32) | b; };
  for (uint32_t a = 0; a < num_nodes; ++a) block_keys.push_back(key(a, a));
  for (const auto& [a, b] : graph.edges) {
    block_keys.push_back(key(a, b));
    block_keys.push_back(key(b, a));
  }
  for (const std::vector<Row>* list : {&rows, &landmark_rows}) {
    for (const Row& row : *list) {
      for (uint32_t a : row.node) {
        for (uint32_t b : row.node) block_keys.push_back(key(a, b));
      }
    }
  }
  std::sort(block_keys.begin(), block_keys.end());
  block_keys.erase(std::unique(block_keys.begin(), block_keys.end()), block_keys.end());
  auto block_of = [&](uint32_t a, uint32_t b) {
    return static_cast<size_t>(std::lower_bound(block_keys.begin(), block_keys.end(), key(a, b)) -
                               block_keys.begin());
  };
  using Sparse = Eigen::SparseMatrix<double>;
  const Eigen::Index dim = static_cast<Eigen::Index>(4 * num_nodes);
  Sparse system(dim, dim);
  {
    std::vector<Eigen::Triplet<double>> pattern;
    pattern.reserve(16 * block_keys.size());
    for (uint64_t k : block_keys) {
      const Eigen::Index a = static_cast<Eigen::Index>(k >> 32),
                         b = static_cast<Eigen::Index>(k & 0xFFFFFFFFu);
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) pattern.emplace_back(4 * a + r, 4 * b + c, 0.0);
      }
    }
    system.setFromTriplets(pattern.begin(), pattern.end());
  }
  // Where entry (r, c) of each block sits in the matrix's value array.
  std::vector<Eigen::Index> position(16 * block_keys.size());
  for (size_t bk = 0; bk < block_keys.size(); ++bk) {
    const Eigen::Index a = static_cast<Eigen::Index>(block_keys[bk] >> 32);
    const Eigen::Index b = static_cast<Eigen::Index>(block_keys[bk] & 0xFFFFFFFFu);
    for (int c = 0; c < 4; ++c) {
      const Eigen::Index column = 4 * b + c;
      const auto* first = system.innerIndexPtr() + system.outerIndexPtr()[column];
      const auto* last = system.innerIndexPtr() + system.outerIndexPtr()[column + 1];
      const Eigen::Index at = std::lower_bound(first, last, 4 * a) - system.innerIndexPtr();
      for (int r = 0; r < 4; ++r) position[16 * bk + 4 * r + c] = at + r;
    }
  }
  // Per row, the blocks of its node pairs.
  auto row_blocks = [&](const Row& row) {
    std::vector<size_t> blocks;
    for (uint32_t a : row.node) {
      for (uint32_t b : row.node) blocks.push_back(block_of(a, b));
    }
    return blocks;
  };
  std::vector<std::vector<size_t>> vertex_blocks(n), landmark_blocks;
  for (size_t v = 0; v < n; ++v) vertex_blocks[v] = row_blocks(rows[v]);
  for (const Row& row : landmark_rows) landmark_blocks.push_back(row_blocks(row));
  std::vector<size_t> diagonal_block(num_nodes);
  for (uint32_t a = 0; a < num_nodes; ++a) diagonal_block[a] = block_of(a, a);
  std::vector<std::array<size_t, 2>> edge_blocks;
  for (const auto& [a, b] : graph.edges) edge_blocks.push_back({block_of(a, b), block_of(b, a)});

  // Unknowns: X (4 num_nodes x 3), the nodes' affine transforms, starting at the identity.
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(dim, 3);
  for (size_t a = 0; a < num_nodes; ++a) X.block<3, 3>(4 * a, 0).setIdentity();
  const Eigen::MatrixXd identity = X;
  auto apply = [&](const Row& row) -> Vec3 {
    Vec3 p = Vec3::Zero();
    for (size_t k = 0; k < row.node.size(); ++k) {
      p += X.block<4, 3>(4 * row.node[k], 0).transpose() * row.coefficient[k];
    }
    return p;
  };
  auto add_block = [&](size_t block, const Eigen::Matrix4d& m) {
    double* values = system.valuePtr();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) values[position[16 * block + 4 * r + c]] += m(r, c);
    }
  };
  auto add_row = [&](const Row& row, const std::vector<size_t>& blocks, double w, const Vec3& to,
                     Eigen::MatrixXd* rhs) {
    const size_t m = row.node.size();
    for (size_t a = 0; a < m; ++a) {
      for (size_t b = 0; b < m; ++b) {
        add_block(blocks[a * m + b], w * row.coefficient[a] * row.coefficient[b].transpose());
      }
      rhs->block<4, 3>(4 * row.node[a], 0) += w * row.coefficient[a] * to.transpose();
    }
  };

  // Correspondences of the current deformation: the closest target points, accepted (weight 1)
  // when inside the target, near enough and with compatible normals.
  std::vector<double> weight(n, 0);
  std::vector<Vec3> match(n), current(n);
  // Connected components of the reference; a component other than the largest with fewer
  // than kMinMatchedFraction of its vertices matched is absent from the target (the ears of the
  // reference on a face without), and its matches are dropped.
  const std::vector<uint32_t> component = Components(n, reference_triangles);
  const uint32_t num_components =
      component.empty() ? 0 : *std::max_element(component.begin(), component.end()) + 1;
  std::vector<size_t> component_size(num_components, 0);
  for (uint32_t c : component) ++component_size[c];
  const uint32_t largest = static_cast<uint32_t>(
      std::max_element(component_size.begin(), component_size.end()) - component_size.begin());
  std::vector<char> absent(num_components, 0);
  auto correspond = [&]() {
    for (size_t i = 0; i < n; ++i) current[i] = graph.count[i] ? apply(rows[i]) : rest[i];
    const std::vector<Vec3> normals = VertexNormals(current, reference_triangles);
    const ClosestPointIndex current_index(current, reference_triangles);
    const double mutual = kMutualDistance * MedianEdgeLength(current, ref_edges);
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; ++i) {
      weight[i] = 0;
      if (graph.count[i] == 0) continue;
      const ClosestPoint q = tgt_index.Query(current[i]);
      match[i] = q.point;
      const Vec3& nt = tgt_normals[q.triangle];
      const bool normals_ok =
          normals[i].isZero() || nt.isZero() || std::abs(normals[i].dot(nt)) >= kMinNormalCosine;
      if (q.distance <= kMaxMatchDistance && normals_ok &&
          !tgt_boundary.Contains(tgt.triangles[q.triangle], q.bary) &&
          (current_index.Query(q.point).point - current[i]).norm() <=
              kMutualFraction * q.distance + mutual) {
        weight[i] = 1;
      }
    }
    std::vector<size_t> matched(num_components, 0);
    for (size_t i = 0; i < n; ++i) matched[component[i]] += weight[i] > 0;
    for (uint32_t c = 0; c < num_components; ++c) {
      absent[c] = c != largest && matched[c] < kMinMatchedFraction * component_size[c];
    }
    for (size_t i = 0; i < n; ++i) {
      if (absent[component[i]]) weight[i] = 0;
    }
  };

  // The stiffness term sums over node edges, the data term over vertices: scaled by the vertices
  // per node, a stiffness means the same for any node spacing.
  const double per_node =
      static_cast<double>(n) / static_cast<double>(std::max<size_t>(1, num_nodes));
  Eigen::SimplicialLDLT<Sparse> solver;
  solver.analyzePattern(system);
  const double alpha0 = options.stiffness.empty() ? 1 : options.stiffness.front();
  for (double alpha : options.stiffness) {
    ++result.steps;
    for (int solve = 0; solve < options.max_solves_per_step; ++solve) {
      correspond();
      std::fill(system.valuePtr(), system.valuePtr() + system.nonZeros(), 0.0);
      Eigen::MatrixXd rhs = kTikhonov * identity;
      const double stiffness = alpha * per_node;
      Eigen::Matrix4d g2 = Eigen::Matrix4d::Identity();
      g2(3, 3) = kGamma * kGamma;
      for (uint32_t a = 0; a < num_nodes; ++a) {
        add_block(diagonal_block[a], kTikhonov * Eigen::Matrix4d::Identity());
      }
      for (size_t e = 0; e < graph.edges.size(); ++e) {
        add_block(diagonal_block[graph.edges[e].first], stiffness * g2);
        add_block(diagonal_block[graph.edges[e].second], stiffness * g2);
        add_block(edge_blocks[e][0], -stiffness * g2);
        add_block(edge_blocks[e][1], -stiffness * g2);
      }
      for (size_t i = 0; i < n; ++i) {
        if (weight[i] > 0) add_row(rows[i], vertex_blocks[i], weight[i], match[i], &rhs);
      }
      if (use_landmarks) {
        const double beta = kLandmarkWeight * static_cast<double>(n) * alpha / alpha0;
        for (size_t l = 0; l < landmark_rows.size(); ++l) {
          add_row(landmark_rows[l], landmark_blocks[l], beta, lm_targets[l], &rhs);
        }
      }
      solver.factorize(system);
      if (solver.info() != Eigen::Success) {
        throw InputError("non-rigid registration: the sparse system could not be factorised");
      }
      const Eigen::MatrixXd next = solver.solve(rhs);
      const double change = (next - X).norm() / std::sqrt(static_cast<double>(num_nodes));
      X = next;
      ++result.solves;
      if (change < options.step_tolerance) break;
    }
  }
  correspond();
  double inliers = 0;
  for (double w : weight) inliers += w;
  result.inlier_fraction = inliers / static_cast<double>(n);
  std::vector<Vec3> smooth(n), tgt_original;
  for (size_t i = 0; i < n; ++i) smooth[i] = centre + radius * current[i];
  for (const Vec3& v : tgt.vertices) tgt_original.push_back(centre + radius * v);
  {
    const ClosestPointIndex deformed_index(smooth, reference_triangles);
    const ClosestPointIndex target_index(tgt_original, tgt.triangles);
    result.rms = SymmetricRms(deformed_index, target_index);
  }
  result.absent.resize(n);
  for (size_t i = 0; i < n; ++i) result.absent[i] = absent[component[i]];
  // As Amberg et al.'s last step: the matched vertices move onto their closest target points.
  for (size_t i = 0; i < n; ++i) {
    const bool snap = weight[i] > 0 && !options.stiffness.empty();
    result.vertices[i] = snap ? Vec3(centre + radius * match[i]) : smooth[i];
  }
  return result;
}

TransferResult TransferTopology(const TriangleMesh& reference, const Topology& reference_topology,
                                const TriangleMesh& target, const TransferOptions& options,
                                const std::string& source) {
  if (reference_topology.num_vertices != reference.NumVertices()) {
    throw InputError(fmt::format("reference: the mesh has {} vertices, its descriptor \"{}\" {}",
                                 reference.NumVertices(), reference_topology.name,
                                 reference_topology.num_vertices));
  }
  if (reference_topology.keypoints7.size() != static_cast<size_t>(kNumKeypoints)) {
    throw InputError(
        fmt::format("reference: the descriptor \"{}\" has no keypoints7", reference_topology.name));
  }
  const Surface ref = PrepareSurface(reference, "reference");
  const Surface tgt = PrepareSurface(target, source);
  std::vector<Vec3> ref_keypoints;
  for (const SurfacePoint& p : reference_topology.keypoints7) {
    ref_keypoints.push_back(p.Evaluate(ref.vertices));
  }

  TransferResult out;
  TransferReport& report = out.report;
  std::vector<Vec3> tgt_keypoints;
  SurfaceAlignment alignment;
  if (!options.target_keypoints.empty()) {
    if (options.target_keypoints.size() != static_cast<size_t>(kNumKeypoints)) {
      throw InputError(fmt::format("{}: {} keypoint vertex ids given, 7 needed (NoW order)", source,
                                   options.target_keypoints.size()));
    }
    for (size_t k = 0; k < options.target_keypoints.size(); ++k) {
      const uint32_t id = options.target_keypoints[k];
      if (id >= tgt.vertices.size()) {
        throw InputError(fmt::format("{}: keypoint {} is vertex {}, but the mesh has {} vertices",
                                     source, k, id, tgt.vertices.size()));
      }
      for (size_t j = 0; j < k; ++j) {
        if (options.target_keypoints[j] == id) {
          throw InputError(
              fmt::format("{}: keypoints {} and {} are the same vertex {}", source, j, k, id));
        }
      }
      tgt_keypoints.push_back(tgt.vertices[id]);
    }
    alignment = AlignByKeypoints(reference, target, ref_keypoints, tgt_keypoints, source);
  } else {
    alignment = AlignAutomatically(reference, target, source);
    report.automatic = true;
  }
  report.alignment_starts = alignment.starts;
  report.target_from_reference = alignment.target_from_reference;
  report.alignment_rms = alignment.rms;
  report.alignment_iterations = alignment.iterations;
  if (!tgt_keypoints.empty()) {
    double sum = 0;
    for (int k = 0; k < kNumKeypoints; ++k) {
      sum += (alignment.target_from_reference * ref_keypoints[k] - tgt_keypoints[k]).squaredNorm();
    }
    report.keypoint_rms = std::sqrt(sum / kNumKeypoints);
  }

  const std::vector<Vec3> aligned = Transformed(alignment.target_from_reference, ref.vertices);
  const NicpResult nicp = RegisterNonRigid(aligned, ref.triangles, target,
                                           reference_topology.keypoints7, tgt_keypoints, options);
  report.nicp_nodes = nicp.nodes;
  report.nicp_steps = nicp.steps;
  report.nicp_solves = nicp.solves;
  report.registration_rms = nicp.rms;
  report.nicp_inlier_fraction = nicp.inlier_fraction;

  // Labels from the closest points on the deformed reference.
  std::vector<Triangle> present;  // the deformed reference without its absent parts
  for (const Triangle& t : ref.triangles) {
    if (!nicp.absent[t[0]]) present.push_back(t);
  }
  const ClosestPointIndex deformed_index(nicp.vertices, present);
  const Boundary present_boundary(nicp.vertices.size(), CollectEdges(present));
  const ClosestPointIndex target_index(tgt.vertices, tgt.triangles);
  report.edge_length = std::max(MedianEdgeLength(tgt.vertices, CollectEdges(tgt.triangles)),
                                MedianEdgeLength(nicp.vertices, CollectEdges(ref.triangles)));
  const double max_distance = options.max_label_distance * report.edge_length;
  report.label_distance = max_distance;
  const double beyond_boundary =
      kBeyondBoundary * MedianEdgeLength(tgt.vertices, CollectEdges(tgt.triangles));
  const std::vector<uint32_t> masks = reference_topology.VertexRegionMasks();
  const size_t num_regions = std::min<size_t>(reference_topology.region_names.size(), 32);
  // The regions of each reference vertex and its neighbours.
  std::vector<uint32_t> ring_masks = masks;
  for (const auto& [a, b] : CollectEdges(ref.triangles).edges) {
    ring_masks[a] |= masks[b];
    ring_masks[b] |= masks[a];
  }
  // Forward: a target vertex takes the regions whose barycentric mass at its closest point on
  // the deformed reference is at least 1/2; `touched` are the regions of that triangle's
  // vertices and their neighbours.
  std::vector<uint32_t> target_masks(tgt.vertices.size(), 0), touched(tgt.vertices.size(), 0);
#pragma omp parallel for schedule(static)
  for (size_t j = 0; j < tgt.vertices.size(); ++j) {
    const ClosestPoint q = deformed_index.Query(tgt.vertices[j]);
    if (!(q.distance <= max_distance)) continue;
    const Triangle& t = present[q.triangle];
    if (q.distance > beyond_boundary && present_boundary.Contains(t, q.bary)) continue;
    for (size_t r = 0; r < num_regions; ++r) {
      double mass = 0;
      for (int k = 0; k < 3; ++k) mass += (masks[t[k]] >> r & 1u) ? q.bary[k] : 0.0;
      if (mass >= 0.5) target_masks[j] |= 1u << r;
    }
    touched[j] = ring_masks[t[0]] | ring_masks[t[1]] | ring_masks[t[2]];
  }
  // Reverse: a deformed reference vertex on the target surface passes its regions to the target
  // vertex of largest weight at its closest point (ties to the lowest k, as protocol 2.4), those
  // the target vertex's own closest point touches.
  const double on_surface =
      kOnSurface * MedianEdgeLength(nicp.vertices, CollectEdges(ref.triangles));
  std::vector<int64_t> hit(nicp.vertices.size(), -1);
#pragma omp parallel for schedule(static)
  for (size_t i = 0; i < nicp.vertices.size(); ++i) {
    if (masks[i] == 0 || nicp.absent[i]) continue;
    const ClosestPoint q = target_index.Query(nicp.vertices[i]);
    if (!(q.distance <= on_surface)) continue;
    int k = 0;
    for (int m = 1; m < 3; ++m) {
      if (q.bary[m] > q.bary[k]) k = m;
    }
    hit[i] = tgt.triangles[q.triangle][k];
  }
  for (size_t i = 0; i < hit.size(); ++i) {
    if (hit[i] >= 0) target_masks[hit[i]] |= masks[i] & touched[hit[i]];
  }

  Topology& topo = out.topology;
  topo.name = options.name;
  topo.num_vertices = static_cast<uint32_t>(tgt.vertices.size());
  for (size_t r = 0; r < reference_topology.region_names.size() && r < 32; ++r) {
    std::vector<uint32_t> ids;
    for (size_t j = 0; j < target_masks.size(); ++j) {
      if (target_masks[j] >> r & 1u) ids.push_back(static_cast<uint32_t>(j));
    }
    report.region_names.push_back(reference_topology.region_names[r]);
    report.region_sizes.push_back(ids.size());
    if (ids.empty()) continue;
    topo.region_names.push_back(reference_topology.region_names[r]);
    topo.region_vertices.push_back(std::move(ids));
  }
  for (uint32_t m : target_masks) report.unlabelled_vertices += m == 0;

  for (const SurfacePoint& p : reference_topology.keypoints7) {
    const ClosestPoint q = target_index.Query(p.Evaluate(nicp.vertices));
    SurfacePoint projected;
    projected.vertices = tgt.triangles[q.triangle];
    for (int k = 0; k < 3; ++k) projected.bary[k] = q.bary[k];
    report.projected_keypoints.push_back(projected);
  }
  if (!options.target_keypoints.empty()) {
    for (uint32_t id : options.target_keypoints) {
      SurfacePoint p;
      p.vertices = {id, id, id};
      topo.keypoints7.push_back(p);
    }
  } else {
    topo.keypoints7 = report.projected_keypoints;
  }
  if (options.write_triangles) topo.triangles = tgt.triangles;
  return out;
}

}  // namespace ssme

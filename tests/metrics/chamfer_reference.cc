// The CD protocol (metrics/chamfer.h) against a brute-force evaluation of protocol 3 written from
// its text: the closest point of every GT vertex on every predicted triangle in double precision
// (Ericson's region test, "Real-Time Collision Detection" 5.1.5), the keypoint similarity and the
// ICP re-estimations with Eigen::umeyama (a proper rotation, checked), the ICP loop as protocol 3.3
// words it (closest points on the transformed predicted surface for each GT vertex of the
// alignment set, re-estimate, compose; stop when the mean squared distance decreased by less than
// 1e-4 of its previous value or rose, or after 200 re-estimations; the last transform is the
// result), and per region the mean, median and population std pooled over the GT vertices of all
// evaluated frames (protocol 3.4). The scenes: a face-like height field (nose, eye sockets, a mouth
// that opens over the sequence) against a prediction on a coarser grid with the other cell
// diagonal, a non-rigid deformation and its own similarity frame; keypoints on both sides as
// vertices and as triangles with barycentric weights, the predicted ones a few millimetres off so
// that ICP has work to do; every other frame evaluated, one of them missing from the prediction;
// overlapping regions, one the prediction does not declare and one the GT lacks. The library
// (BVH queries through T^-1, cached candidate lists, a precomputed Umeyama target) must agree up
// to rounding.

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/sequence.h"
#include "core/topology.h"
#include "grid_triangles.h"
#include "metrics/chamfer.h"

// Part of metrics_chamfer_test (tests/metrics/extra.cmake); its own namespace keeps its helpers
// apart from chamfer_test.cc's when the unity builds compile both as one translation unit.
namespace ssme::spec_reference_cd {
namespace {

using Vec = Eigen::Vector3d;

constexpr int kFrames = 7;
constexpr int kFrameStep = 2;           // frames 0, 2, 4, 6 are evaluated
constexpr int kMissing[] = {2, 3};      // predicted frames left out; only 2 is an evaluated slot
constexpr int kMaxReestimations = 200;  // protocol 3.3
constexpr double kRelativeDecrease = 1e-4;

// ---- The reference: protocol 3 by hand. ----

// The closest point of p on triangle abc (Ericson, RTCD 5.1.5: the Voronoi regions of the
// vertices, then of the edges, else the face).
Vec ClosestOnTriangle(const Vec& p, const Vec& a, const Vec& b, const Vec& c) {
  const Vec ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Deliberate departures from protocol 3, to show that the comparison notices them.
enum class Mutation {
  kNone,
  kPointToVertex,  // the nearest predicted vertex instead of the nearest surface point (3.3, 3.4)
  kNoIcp,          // the keypoint alignment only (3.3)
  kSampleStd,      // std with n - 1 (3.4 asks for the population std)
  kLooseStop,      // stop when msd decreased by less than 1e-3 (3.3 says 1e-4)
};

// The closest point of p on the surface (brute force over every triangle).
Vec ClosestOnSurface(const Vec& p, const std::vector<Vec>& v, const std::vector<Triangle>& tris,
                     Mutation mutation) {
  Vec best = v[tris[0][0]];
  double best_d2 = INFINITY;
  for (const Triangle& f : tris) {
    if (mutation == Mutation::kPointToVertex) {
      for (uint32_t k : f) {
        if ((v[k] - p).squaredNorm() < best_d2) {
          best_d2 = (v[k] - p).squaredNorm();
          best = v[k];
        }
      }
      continue;
    }
    const Vec q = ClosestOnTriangle(p, v[f[0]], v[f[1]], v[f[2]]);
    const double d2 = (q - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = q;
    }
  }
  return best;
}

struct Sim {
  double s = 1;
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Vec t = Vec::Zero();
  Vec operator()(const Vec& x) const { return s * (r * x) + t; }
};

// (a ∘ b)(x) = a(b(x)).
Sim Compose(const Sim& a, const Sim& b) { return {a.s * b.s, a.r * b.r, a.s * (a.r * b.t) + a.t}; }

Sim Inverse(const Sim& a) { return {1 / a.s, a.r.transpose(), -(a.r.transpose() * a.t) / a.s}; }

// A precondition of the reference: fails the test case if it does not hold, without adding to
// the assertion count at every call (the fits run ~1000 times).
void Expect(bool ok, const char* what) {
  if (!ok) FAIL("reference precondition: " << what);
}

// The least-squares similarity (or rigid transform) dst ≈ T(src) (Umeyama, protocol 3.2): a proper
// rotation, and the points must span at least a plane.
Sim Fit(const std::vector<Vec>& src, const std::vector<Vec>& dst, bool with_scale) {
  Expect(src.size() == dst.size() && src.size() >= 3, "at least 3 pairs");
  Eigen::Matrix3Xd x(3, src.size()), y(3, dst.size());
  for (size_t i = 0; i < src.size(); ++i) {
    x.col(i) = src[i];
    y.col(i) = dst[i];
  }
  for (const Eigen::Matrix3Xd* m : {&x, &y}) {
    const Eigen::Matrix3Xd centred = m->colwise() - m->rowwise().mean();
    const Vec sv = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
    Expect(sv[1] > 1e-6 * sv[0], "not collinear");
  }
  const Eigen::Matrix4d m = Eigen::umeyama(x, y, with_scale);
  Sim out;
  const Eigen::Matrix3d sr = m.topLeftCorner<3, 3>();
  out.s = std::cbrt(sr.determinant());
  Expect(out.s > 0, "det(s R) > 0: no reflection");
  out.r = sr / out.s;
  out.t = m.topRightCorner<3, 1>();
  Expect(std::abs(out.r.determinant() - 1) < 1e-12, "a rotation");
  Expect(with_scale || std::abs(out.s - 1) < 1e-12, "no scale in rigid mode");
  return out;
}

using Floats = std::vector<Eigen::Vector3f>;

struct Keypoint {  // sum_k w[k] X[v[k]]
  std::array<uint32_t, 3> v;
  std::array<double, 3> w;
};

Vec Evaluate(const Keypoint& k, const std::vector<Vec>& x) {
  return k.w[0] * x[k.v[0]] + k.w[1] * x[k.v[1]] + k.w[2] * x[k.v[2]];
}

struct Scene {
  std::vector<Triangle> gt_tris, pred_tris;
  std::vector<Floats> gt;                   // every frame
  std::vector<std::optional<Floats>> pred;  // kMissing left out
  std::vector<Keypoint> gt_keypoints, pred_keypoints;
  std::vector<std::string> gt_regions;                 // GT region names
  std::vector<std::vector<uint32_t>> gt_region_verts;  // and their vertices
  std::vector<std::string> pred_regions;               // the regions the prediction declares
  std::vector<Sim> pred_from_gt;                       // the similarity the prediction was put in
};

struct RefFrame {
  int frame = 0;
  Sim keypoint_fit, result;
  int iterations = 0;
  bool converged = false;
  double msd = 0;
  size_t alignment_size = 0;
};

struct RefStats {
  double mean = 0, median = 0, std = 0;
  size_t count = 0;
};

struct RefOutput {
  std::vector<RefFrame> frames;
  std::vector<int> skipped;
  std::vector<std::optional<RefStats>> regions;  // per reported region; null as protocol 3.4 says
};

RefOutput Reference(const Scene& scene, CdAlignment mode, const std::string& alignment_region,
                    const std::vector<std::string>& reported, Mutation mutation = Mutation::kNone,
                    int max_reestimations = kMaxReestimations) {
  auto region_of = [&](const std::string& name) -> const std::vector<uint32_t>* {
    for (size_t r = 0; r < scene.gt_regions.size(); ++r) {
      if (scene.gt_regions[r] == name) return &scene.gt_region_verts[r];
    }
    return nullptr;
  };
  const std::vector<uint32_t>* align = region_of(alignment_region);
  REQUIRE(align != nullptr);
  const bool with_scale = mode == CdAlignment::kSimilarity;
  RefOutput out;
  std::vector<std::vector<double>> pooled(reported.size());
  for (int t = 0; t < kFrames; t += kFrameStep) {
    if (!scene.pred[t]) {  // missing predicted frames are skipped (protocol 3.3)
      out.skipped.push_back(t);
      continue;
    }
    std::vector<Vec> g, p;
    for (const auto& x : scene.gt[t]) g.push_back(x.cast<double>());
    for (const auto& x : *scene.pred[t]) p.push_back(x.cast<double>());
    RefFrame f;
    f.frame = t;
    f.alignment_size = align->size();
    // protocol 3.2: the keypoint similarity (rigid mode: no scale here either); mode none:
    // identity.
    Sim T;
    if (mode != CdAlignment::kNone) {
      std::vector<Vec> pk, gk;
      for (int k = 0; k < 7; ++k) {
        pk.push_back(Evaluate(scene.pred_keypoints[k], p));
        gk.push_back(Evaluate(scene.gt_keypoints[k], g));
      }
      T = Fit(pk, gk, with_scale);
    }
    f.keypoint_fit = T;
    // msd over the alignment set with the closest points on T(P) (protocol 3.3).
    auto msd_at = [&](const Sim& transform, std::vector<Vec>* closest) {
      std::vector<Vec> moved;
      for (const Vec& x : p) moved.push_back(transform(x));
      closest->clear();
      double sum = 0;
      for (uint32_t i : *align) {
        closest->push_back(ClosestOnSurface(g[i], moved, scene.pred_tris, mutation));
        sum += (closest->back() - g[i]).squaredNorm();
      }
      return sum / align->size();
    };
    std::vector<Vec> q, targets;
    for (uint32_t i : *align) targets.push_back(g[i]);
    double msd = msd_at(T, &q);
    if (mode != CdAlignment::kNone && mutation != Mutation::kNoIcp) {
      for (int k = 1; k <= max_reestimations; ++k) {
        T = Compose(Fit(q, targets, with_scale), T);  // re-estimate from the pairs, compose
        const double previous = msd;
        msd = msd_at(T, &q);
        f.iterations = k;
        // Stop when msd decreased by less than 1e-4 of its previous value, or rose.
        const double tolerance = mutation == Mutation::kLooseStop ? 1e-3 : kRelativeDecrease;
        if (previous - msd < tolerance * previous) {
          f.converged = true;
          break;
        }
      }
    }
    f.result = T;  // the last transform (protocol 3.3)
    f.msd = msd;
    // protocol 3.4: the distance of each GT vertex to the aligned predicted surface.
    std::vector<Vec> moved;
    for (const Vec& x : p) moved.push_back(T(x));
    for (size_t r = 0; r < reported.size(); ++r) {
      if (const std::vector<uint32_t>* verts = region_of(reported[r])) {
        for (uint32_t i : *verts) {
          pooled[r].push_back(
              (ClosestOnSurface(g[i], moved, scene.pred_tris, mutation) - g[i]).norm());
        }
      }
    }
    out.frames.push_back(f);
  }
  for (size_t r = 0; r < reported.size(); ++r) {
    const bool declared = std::find(scene.pred_regions.begin(), scene.pred_regions.end(),
                                    reported[r]) != scene.pred_regions.end();
    if (!region_of(reported[r]) || !declared || pooled[r].empty()) {
      out.regions.emplace_back();
      continue;
    }
    std::vector<double> d = pooled[r];
    RefStats s;
    s.count = d.size();
    for (double x : d) s.mean += x;
    s.mean /= d.size();
    double var = 0;
    for (double x : d) var += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(var / (mutation == Mutation::kSampleStd ? d.size() - 1 : d.size()));
    std::sort(d.begin(), d.end());
    const size_t n = d.size();
    s.median = n % 2 ? d[n / 2] : 0.5 * (d[n / 2 - 1] + d[n / 2]);
    out.regions.push_back(s);
  }
  return out;
}

// ---- The scenes. ----

struct Grid {
  std::vector<Eigen::Vector2d> uv;
  std::vector<Triangle> tris;
  int nx = 0, ny = 0;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
};

// nx x ny vertices over [x0, x1] x [y0, y1]; `flip` picks the other cell diagonal.
Grid MakeGrid(int nx, int ny, double x0, double x1, double y0, double y1, bool flip) {
  Grid s{{}, {}, nx, ny, x0, x1, y0, y1};
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      s.uv.emplace_back(x0 + (x1 - x0) * i / (nx - 1), y0 + (y1 - y0) * j / (ny - 1));
    }
  }
  s.tris = test::GridTriangles(nx, ny, flip);
  return s;
}

// The point of parameter (x, y) on the grid: its triangle and barycentric weights.
Keypoint Locate(const Grid& s, const Eigen::Vector2d& x) {
  const double fx = (x.x() - s.x0) / (s.x1 - s.x0) * (s.nx - 1);
  const double fy = (x.y() - s.y0) / (s.y1 - s.y0) * (s.ny - 1);
  const int i = std::clamp(static_cast<int>(fx), 0, s.nx - 2);
  const int j = std::clamp(static_cast<int>(fy), 0, s.ny - 2);
  const size_t cell = 2 * (static_cast<size_t>(j) * (s.nx - 1) + i);
  for (size_t f = cell; f < cell + 2; ++f) {
    const Triangle& t = s.tris[f];
    Eigen::Matrix2d m;
    m << s.uv[t[1]] - s.uv[t[0]], s.uv[t[2]] - s.uv[t[0]];
    const Eigen::Vector2d b = m.inverse() * (x - s.uv[t[0]]);
    if (b.x() >= 0 && b.y() >= 0 && b.x() + b.y() <= 1) {
      return {t, {1 - b.x() - b.y(), b.x(), b.y()}};
    }
  }
  FAIL("parameter outside the grid");
  return {};
}

Keypoint NearestVertex(const Grid& s, const Eigen::Vector2d& x) {
  uint32_t best = 0;
  for (uint32_t i = 0; i < s.uv.size(); ++i) {
    if ((s.uv[i] - x).squaredNorm() < (s.uv[best] - x).squaredNorm()) best = i;
  }
  return {{best, best, best}, {1, 0, 0}};
}

double Sq(double x) { return x * x; }

// A face-like height field in mm (x right, y up, z towards the viewer): a curved mask with a
// nose, two eye sockets and a mouth that opens with `open`.
Vec Face(const Eigen::Vector2d& uv, double open) {
  const double x = uv.x(), y = uv.y();
  const double nose = 16 * std::exp(-(Sq(x) / (2 * Sq(0.13)) + Sq(y + 0.02) / (2 * Sq(0.28))));
  const double eyes = -5 * (std::exp(-(Sq(x + 0.35) + Sq(y - 0.32)) / (2 * Sq(0.1))) +
                            std::exp(-(Sq(x - 0.35) + Sq(y - 0.32)) / (2 * Sq(0.1))));
  const double mouth =
      -(1 + 2 * open) * std::exp(-(Sq(x) / (2 * Sq(0.22)) + Sq(y + 0.5) / (2 * Sq(0.1))));
  return {70 * x, 85 * y, 45 * (1 - 0.45 * x * x - 0.3 * y * y) + nose + eyes + mouth};
}

// Keypoint parameters in NoW order (protocol 3.1; the subject's right is -x).
const Eigen::Vector2d kKeypointUv[7] = {{-0.52, 0.32}, {-0.2, 0.32},  {0.2, 0.32}, {0.52, 0.32},
                                        {0, -0.2},     {-0.28, -0.5}, {0.28, -0.5}};

// The GT: a 25 x 25 grid over [-1, 1]^2 (625 vertices), its mouth opening over the frames. The
// prediction: a 16 x 17 grid with the other diagonal over a slightly larger domain, its own
// mouth, a smooth non-rigid error of ~1-2 mm and the similarity `pred_from_gt` of frame t
// (scale `scale` + 0.02 t, `degrees` + 2 t about a moving axis, a translation); its keypoints
// ~2 mm (in the parameter domain) off the GT's.
Scene MakeScene(double scale, double degrees, const Vec& translation,
                double keypoint_offset = 0.03) {
  const Grid gs = MakeGrid(25, 25, -1, 1, -1, 1, false);
  const Grid ps = MakeGrid(16, 17, -1.04, 1.04, -1.05, 1.05, true);
  Scene s;
  s.gt_tris = gs.tris;
  s.pred_tris = ps.tris;
  for (int t = 0; t < kFrames; ++t) {
    Floats g;
    for (const auto& uv : gs.uv) g.push_back(Face(uv, 0.15 * t).cast<float>());
    s.gt.push_back(g);
    Sim m;
    m.s = scale + 0.02 * t;
    m.r =
        Eigen::AngleAxisd((degrees + 2 * t) * M_PI / 180, Vec(0.3 + 0.05 * t, 1, 0.2).normalized())
            .toRotationMatrix();
    m.t = translation + Vec(0, t, -0.5 * t);
    s.pred_from_gt.push_back(m);
    Floats p;
    for (const auto& uv : ps.uv) {
      const double x = uv.x(), y = uv.y();
      const Vec warp(0.6 * std::sin(3 * y + t), 0.5 * std::cos(2 * x),
                     1.5 * std::sin(2.1 * x + 1.7 * y + 0.4 * t));
      p.push_back(m(Face(uv, 0.12 * t) + warp).cast<float>());
    }
    s.pred.push_back(p);
  }
  for (int t : kMissing) s.pred[t].reset();
  for (int k = 0; k < 7; ++k) {
    // GT: the subnasale as a triangle point, the others as vertices.
    s.gt_keypoints.push_back(k == 4 ? Locate(gs, kKeypointUv[k])
                                    : NearestVertex(gs, kKeypointUv[k]));
    // Prediction: off by up to ~0.03 in the parameter domain (~2 mm); the right-eye outer corner
    // as a vertex, the others as triangle points.
    const Eigen::Vector2d uv =
        kKeypointUv[k] +
        keypoint_offset * Eigen::Vector2d(std::sin(1.7 * k + 0.3), std::cos(2.3 * k));
    s.pred_keypoints.push_back(k == 0 ? NearestVertex(ps, uv) : Locate(ps, uv));
  }
  s.gt_regions = {"face", "nose", "lower", "ears"};
  s.gt_region_verts.resize(4);
  for (uint32_t i = 0; i < gs.uv.size(); ++i) {
    const double x = gs.uv[i].x(), y = gs.uv[i].y();
    if (x * x + y * y < Sq(0.75)) s.gt_region_verts[0].push_back(i);
    if (Sq(x / 0.3) + Sq((y + 0.05) / 0.4) < 1) s.gt_region_verts[1].push_back(i);
    if (y < -0.3) s.gt_region_verts[2].push_back(i);  // half inside "face", half outside
    if (std::abs(x) > 0.85) s.gt_region_verts[3].push_back(i);
  }
  s.pred_regions = {"face", "nose", "lower"};  // no ears
  return s;
}

SurfacePoint ToSurfacePoint(const Keypoint& k) {
  SurfacePoint p;
  p.vertices = k.v;
  p.bary = k.w;
  return p;
}

CdSequenceResult RunLibrary(const Scene& s, CdAlignment mode,
                            const std::vector<std::string>& reported, int max_iterations) {
  std::vector<std::optional<MeshFrame>> gt_frames, pred_frames;
  for (int t = 0; t < kFrames; ++t) {
    MeshFrame g;
    g.vertices = s.gt[t];
    gt_frames.push_back(g);
    if (s.pred[t]) {
      MeshFrame p;
      p.vertices = *s.pred[t];
      pred_frames.push_back(p);
    } else {
      pred_frames.push_back(std::nullopt);
    }
  }
  const InMemoryFrameSource gt(s.gt_tris, gt_frames), pred(s.pred_tris, pred_frames);
  Topology gt_topo, pred_topo;
  gt_topo.name = "reference-gt";
  gt_topo.num_vertices = s.gt[0].size();
  gt_topo.region_names = s.gt_regions;
  gt_topo.region_vertices = s.gt_region_verts;
  pred_topo.name = "reference-pred";
  pred_topo.num_vertices = s.pred[0]->size();
  pred_topo.region_names = s.pred_regions;
  for (size_t r = 0; r < s.pred_regions.size(); ++r) {
    pred_topo.region_vertices.emplace_back();
    for (uint32_t i = 0; i < pred_topo.num_vertices; ++i)
      pred_topo.region_vertices.back().push_back(i);
  }
  for (int k = 0; k < 7; ++k) {
    gt_topo.keypoints7.push_back(ToSurfacePoint(s.gt_keypoints[k]));
    pred_topo.keypoints7.push_back(ToSurfacePoint(s.pred_keypoints[k]));
  }
  CdInput input;
  input.gt = &gt;
  input.pred = &pred;
  input.gt_topology = &gt_topo;
  input.pred_topology = &pred_topo;
  input.regions = reported;
  CdOptions options;
  options.alignment = mode;
  options.frame_step = kFrameStep;
  options.alignment_set = "region:face";
  options.max_iterations = max_iterations;  // default 200 (protocol 3.3)
  return ComputeCdSequence(input, options);
}

double RotationDeg(const Eigen::Matrix3d& r) { return Eigen::AngleAxisd(r).angle() * 180 / M_PI; }

double RelDiff(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

const std::vector<std::string> kReported = {"face", "nose", "lower", "ears", "cheeks"};

// Compares the library with the reference on `scene`; returns both for further checks.
std::pair<CdSequenceResult, RefOutput> Compare(const Scene& scene, CdAlignment mode,
                                               int max_reestimations = kMaxReestimations) {
  const CdSequenceResult got = RunLibrary(scene, mode, kReported, max_reestimations);
  const RefOutput want =
      Reference(scene, mode, "face", kReported, Mutation::kNone, max_reestimations);
  CHECK(got.skipped_frames == std::vector<int>{2});
  REQUIRE(want.skipped == std::vector<int>{2});
  REQUIRE(got.frames.size() == 3);
  REQUIRE(want.frames.size() == 3);
  for (size_t i = 0; i < want.frames.size(); ++i) {
    const CdFrameResult& g = got.frames[i];
    const RefFrame& w = want.frames[i];
    INFO("frame " << w.frame);
    CHECK(g.frame == w.frame);
    CHECK(g.alignment_size == w.alignment_size);
    CHECK(g.iterations == w.iterations);
    // Protocol 3.3 defines no convergence flag for mode none (no ICP): the library's value is its
    // own.
    if (mode != CdAlignment::kNone) CHECK(g.converged == w.converged);
    const Sim& T = w.result;
    CHECK(g.gt_from_pred.scale == Approx(T.s).epsilon(1e-9));
    CHECK((g.gt_from_pred.rotation - T.r).norm() < 1e-9);
    CHECK((g.gt_from_pred.translation - T.t).norm() < 1e-9 * (1 + T.t.norm()));
    CHECK(g.final_msd == Approx(w.msd).epsilon(1e-6).margin(1e-9));
  }
  REQUIRE(got.regions.size() == kReported.size());
  REQUIRE(want.regions.size() == kReported.size());
  for (size_t r = 0; r < kReported.size(); ++r) {
    INFO("region " << kReported[r]);
    const CdRegionResult& g = got.regions[r];
    CHECK(g.name == kReported[r]);
    REQUIRE(g.cd.has_value() == want.regions[r].has_value());
    if (!g.cd) continue;
    const CdStats& gs = *g.cd;
    const RefStats& ws = *want.regions[r];
    CHECK(gs.count == ws.count);
    CHECK(gs.mean == Approx(ws.mean).epsilon(1e-6).margin(1e-9));
    CHECK(gs.median == Approx(ws.median).epsilon(1e-6).margin(1e-9));
    CHECK(gs.std == Approx(ws.std).epsilon(1e-6).margin(1e-9));
  }
  // protocol 3.4's nulls: "ears" is not declared by the prediction, "cheeks" not by the GT.
  CHECK_FALSE(got.regions[3].cd.has_value());
  CHECK_FALSE(got.regions[4].cd.has_value());
  return {got, want};
}

TEST_CASE("CD equals a brute-force evaluation of protocol 3: similarity alignment", "[cd]") {
  const Scene scene = MakeScene(1.2, 18, Vec(15, -30, 400));
  const auto [got, want] = Compare(scene, CdAlignment::kSimilarity);
  for (size_t i = 0; i < want.frames.size(); ++i) {
    const RefFrame& w = want.frames[i];
    INFO("frame " << w.frame);
    CHECK(got.frames[i].iterations > 3);  // ICP had work to do
    CHECK(w.converged);
    // The keypoint fit is measurably off; the result is near the inverse of the known similarity
    // (up to what the non-rigid error moves).
    const Sim truth = Inverse(scene.pred_from_gt[w.frame]);
    CHECK(RotationDeg(w.keypoint_fit.r * w.result.r.transpose()) > 0.3);
    CHECK(RotationDeg(w.result.r * truth.r.transpose()) < 6);
    CHECK(w.result.s == Approx(truth.s).epsilon(0.03));
  }
  // The distances are a real, non-trivial error (mm): the comparison is not of zeros.
  REQUIRE(want.regions[0]->mean > 0.3);
  REQUIRE(want.regions[0]->count == 3 * want.frames[0].alignment_size);

  // Mutations of the reference move the numbers far beyond the tolerances above.
  const RefOutput to_vertex =
      Reference(scene, CdAlignment::kSimilarity, "face", kReported, Mutation::kPointToVertex);
  CHECK(RelDiff(to_vertex.regions[0]->mean, got.regions[0].cd->mean) > 1e-2);
  const RefOutput no_icp =
      Reference(scene, CdAlignment::kSimilarity, "face", kReported, Mutation::kNoIcp);
  CHECK(RelDiff(no_icp.regions[0]->mean, got.regions[0].cd->mean) > 1e-3);
  const RefOutput sample_std =
      Reference(scene, CdAlignment::kSimilarity, "face", kReported, Mutation::kSampleStd);
  CHECK(RelDiff(sample_std.regions[0]->std, got.regions[0].cd->std) > 1e-4);
  const RefOutput loose =
      Reference(scene, CdAlignment::kSimilarity, "face", kReported, Mutation::kLooseStop);
  for (size_t i = 0; i < loose.frames.size(); ++i) {
    CHECK(loose.frames[i].iterations < got.frames[i].iterations);
    CHECK((loose.frames[i].result.t - got.frames[i].gt_from_pred.translation).norm() > 1e-3);
  }
}

TEST_CASE("CD equals a brute-force evaluation of protocol 3: the re-estimation cap", "[cd]") {
  // protocol 3.3's cap with a lower limit (CdOptions::max_iterations; every frame of this scene
  // needs more than 100): the transform of the last allowed re-estimation is the result,
  // unconverged.
  const Scene scene = MakeScene(1.2, 18, Vec(15, -30, 400));
  const auto [got, want] = Compare(scene, CdAlignment::kSimilarity, 40);
  for (size_t i = 0; i < got.frames.size(); ++i) {
    INFO("frame " << want.frames[i].frame);
    CHECK(got.frames[i].iterations == 40);
    CHECK_FALSE(got.frames[i].converged);
  }
}

TEST_CASE("CD equals a brute-force evaluation of protocol 3: rigid alignment", "[cd]") {
  // A prediction in the GT's units up to 12% (scale 1 + 0.02 t): what rigid mode is for.
  const Scene scene = MakeScene(1.0, 14, Vec(-20, 10, 300));
  const auto [got, want] = Compare(scene, CdAlignment::kRigid);
  for (size_t i = 0; i < got.frames.size(); ++i) {
    INFO("frame " << want.frames[i].frame);
    CHECK(got.frames[i].gt_from_pred.scale == 1);
    CHECK(got.frames[i].iterations > 3);
  }
}

TEST_CASE("CD equals a brute-force evaluation of protocol 3: no alignment", "[cd]") {
  const Scene scene = MakeScene(1.0, 0, Vec(0.5, -0.3, 0.8));
  const auto [got, want] = Compare(scene, CdAlignment::kNone);
  for (const CdFrameResult& f : got.frames) {
    CHECK(f.iterations == 0);
    CHECK(f.gt_from_pred.scale == 1);
    CHECK(f.gt_from_pred.rotation == Eigen::Matrix3d::Identity());
    CHECK(f.gt_from_pred.translation == Vec::Zero());
  }
}

}  // namespace
}  // namespace ssme::spec_reference_cd

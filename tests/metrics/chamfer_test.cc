#include "metrics/chamfer.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>

#include "core/error.h"
#include "io/error_export.h"
#include "metrics/closest_point.h"

namespace ssme {
namespace {

using V = Eigen::Vector3d;

// An analytic "head": an icosphere (subdivided `levels` times) mapped to
// radius * (ax u_x, ay u_y, az u_z) + nose * exp(-angle(u, +z)^2 / (2 0.25^2)) u, with regions and
// NoW keypoints defined on the unit directions u (face towards +z, y up).
struct Head {
  std::vector<V> directions;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Triangle> triangles;
  Topology topology;
};

V Axes(bool sphere) { return sphere ? V(1, 1, 1) : V(1, 1.25, 0.9); }

Head MakeHead(int levels, double radius, bool sphere) {
  Head h;
  const double g = (1 + std::sqrt(5.0)) / 2;
  std::vector<V>& u = h.directions;
  u = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
       {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  for (V& x : u) x.normalize();
  std::vector<Triangle> t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                             {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                             {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                             {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      u.push_back((u[a] + u[b]).normalized());
      return mid[key] = uint32_t(u.size() - 1);
    };
    std::vector<Triangle> next;
    for (const Triangle& f : t) {
      const uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    t = next;
  }
  h.triangles = t;
  const V axes = Axes(sphere);
  const V eye_r = V(-0.35, 0.3, 0.89).normalized(), eye_l = V(0.35, 0.3, 0.89).normalized();
  for (const V& d : u) {
    double relief = 0;
    if (!sphere && d.z() > 0) {
      // An elongated nose and two eye sockets: features that pin every rotation, as a face's do.
      const double ax = std::atan2(d.x(), d.z()), ay = std::atan2(d.y(), d.z());
      relief = 18 * std::exp(-(ax * ax / (2 * 0.12 * 0.12) + ay * ay / (2 * 0.3 * 0.3))) -
               8 * std::exp(-(d - eye_r).squaredNorm() / (2 * 0.1 * 0.1)) -
               8 * std::exp(-(d - eye_l).squaredNorm() / (2 * 0.1 * 0.1));
    }
    h.vertices.push_back((radius * axes.cwiseProduct(d) + relief * d).cast<float>());
  }
  Topology& topo = h.topology;
  topo.name = sphere ? "test-sphere" : "test-head";
  topo.num_vertices = u.size();
  const V mouth = V(0, -0.55, 0.83).normalized();
  std::vector<std::pair<std::string, std::function<bool(const V&)>>> regions = {
      {"face", [](const V& d) { return d.z() > 0.3; }},
      {"eyes",
       [&](const V& d) { return d.dot(eye_r) > std::cos(0.1) || d.dot(eye_l) > std::cos(0.1); }},
      {"nose", [](const V& d) { return d.z() > std::cos(0.35); }},
      {"mouth", [&](const V& d) { return d.dot(mouth) > std::cos(0.15); }},
      {"ears", [](const V& d) { return std::abs(d.x()) > 0.92; }},
      {"rest", [](const V& d) { return d.z() > 0.3 && d.z() <= std::cos(0.5); }},
      {"all", [](const V&) { return true; }}};
  for (auto& [name, in] : regions) {
    topo.region_names.push_back(name);
    topo.region_vertices.emplace_back();
    for (uint32_t i = 0; i < u.size(); ++i) {
      if (in(u[i])) topo.region_vertices.back().push_back(i);
    }
  }
  // NoW order: right-eye outer, right-eye inner, left-eye inner, left-eye outer, subnasale,
  // right mouth corner, left mouth corner (the subject's right is -x).
  const double xy[7][2] = {{-0.5, 0.3}, {-0.15, 0.3},   {0.15, 0.3},  {0.5, 0.3},
                           {0, -0.15},  {-0.25, -0.45}, {0.25, -0.45}};
  for (auto& p : xy) {
    const V d(p[0], p[1], std::sqrt(1 - p[0] * p[0] - p[1] * p[1]));
    uint32_t best = 0;
    for (uint32_t i = 0; i < u.size(); ++i) {
      if (u[i].dot(d) > u[best].dot(d)) best = i;
    }
    SurfacePoint sp;
    sp.vertices = {best, best, best};
    topo.keypoints7.push_back(sp);
  }
  return h;
}

std::vector<Eigen::Vector3f> Transform(const Sim3d& s, const std::vector<Eigen::Vector3f>& v) {
  std::vector<Eigen::Vector3f> out;
  for (const auto& x : v) out.push_back((s * x.cast<double>()).cast<float>());
  return out;
}

MeshFrame Frame(std::vector<Eigen::Vector3f> v) {
  MeshFrame f;
  f.vertices = std::move(v);
  return f;
}

struct Run {
  CdSequenceResult result;
  const CdRegionResult& Region(const std::string& name) const {
    for (const auto& r : result.regions) {
      if (r.name == name) return r;
    }
    throw std::runtime_error("no region " + name);
  }
};

Run Evaluate(const Head& gt, const std::vector<std::optional<MeshFrame>>& gt_frames,
             const std::vector<Triangle>& pred_triangles,
             const std::vector<std::optional<MeshFrame>>& pred_frames, const Topology& pred_topo,
             const CdOptions& options, std::vector<std::string> regions, int export_frame = -1) {
  const InMemoryFrameSource gt_source(gt.triangles, gt_frames, {"000100", "000101", "000102"});
  const InMemoryFrameSource pred_source(pred_triangles, pred_frames);
  CdInput input;
  input.gt = &gt_source;
  input.pred = &pred_source;
  input.gt_topology = &gt.topology;
  input.pred_topology = &pred_topo;
  input.regions = std::move(regions);
  input.export_frame = export_frame;
  return Run{ComputeCdSequence(input, options)};
}

double RotationAngleDeg(const Eigen::Matrix3d& r) {
  return Eigen::AngleAxisd(r).angle() * 180 / M_PI;
}

const std::vector<std::string> kRegions = {"face", "eyes", "nose", "mouth", "ears"};

TEST_CASE("a random similarity of the GT mesh is recovered") {
  const Head gt = MakeHead(4, 80, false);
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 3; ++trial) {
    Sim3d s;
    s.scale = std::uniform_real_distribution<double>(0.5, 2)(rng);
    s.rotation = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    s.translation = V(n(rng), n(rng), n(rng)) * 100;
    Topology pred_topo = gt.topology;
    // The prediction's subnasale as a triangle point: the same surface point on both meshes.
    const Triangle& f = gt.triangles[100];
    pred_topo.keypoints7[4].vertices = f;
    pred_topo.keypoints7[4].bary = {0.2, 0.3, 0.5};
    Head gt_k = gt;
    gt_k.topology.keypoints7[4] = pred_topo.keypoints7[4];
    for (const std::string set : {"region:face", "now_crop"}) {
      CdOptions options;
      options.alignment_set = set;
      const Run run = Evaluate(gt_k, {Frame(gt.vertices)}, gt.triangles,
                               {Frame(Transform(s, gt.vertices))}, pred_topo, options, kRegions);
      REQUIRE(run.result.frames.size() == 1);
      const CdFrameResult& fr = run.result.frames[0];
      const Sim3d truth = s.Inverse();
      CHECK(std::abs(fr.gt_from_pred.scale / truth.scale - 1) < 1e-6);
      CHECK((fr.gt_from_pred.rotation - truth.rotation).norm() < 1e-6);
      double max_error = 0;
      for (const auto& v : gt.vertices) {
        const V p = s * v.cast<double>();
        max_error = std::max(max_error, (fr.gt_from_pred * p - truth * p).norm());
      }
      CHECK(max_error / 80 < 1e-6);  // relative to the head size
      CHECK(fr.converged);
      CHECK(fr.iterations >= 1);
      CHECK(fr.final_msd < 1e-8);
      for (const auto& r : run.result.regions) {
        INFO(r.name << " " << set);
        REQUIRE(r.cd.has_value());
        CHECK(r.cd->mean < 1e-4);
        CHECK(r.cd->median < 1e-4);
        CHECK(r.cd->count == gt.topology.region_vertices[gt.topology.RegionIndex(r.name)].size());
      }
    }
  }
}

TEST_CASE("point-to-surface: GT points on a coarse predicted plane away from its vertices give 0") {
  // GT: a 21 x 21 grid on [0, 100]^2 (z = 0); prediction: the same square as two triangles.
  Head gt;
  for (int j = 0; j <= 20; ++j) {
    for (int i = 0; i <= 20; ++i) gt.vertices.push_back(Eigen::Vector3f(5 * i, 5 * j, 0));
  }
  for (uint32_t j = 0; j < 20; ++j) {
    for (uint32_t i = 0; i < 20; ++i) {
      const uint32_t a = j * 21 + i;
      gt.triangles.push_back({a, a + 1, a + 22});
      gt.triangles.push_back({a, a + 22, a + 21});
    }
  }
  gt.topology.num_vertices = gt.vertices.size();
  gt.topology.region_names = {"face"};
  gt.topology.region_vertices = {{}};
  for (uint32_t i = 0; i < gt.vertices.size(); ++i) gt.topology.region_vertices[0].push_back(i);
  // Seven GT keypoints (grid vertices) and the same points on the two predicted triangles.
  const int grid[7][2] = {{3, 14}, {8, 15}, {12, 15}, {17, 14}, {10, 8}, {6, 4}, {14, 5}};
  Topology pred_topo;
  pred_topo.num_vertices = 4;
  pred_topo.region_names = {"face"};
  pred_topo.region_vertices = {{0, 1, 2, 3}};
  const std::vector<Eigen::Vector3f> pred = {{0, 0, 0}, {100, 0, 0}, {100, 100, 0}, {0, 100, 0}};
  const std::vector<Triangle> pred_tris = {{0, 1, 2}, {0, 2, 3}};
  for (auto& g : grid) {
    const uint32_t v = g[1] * 21 + g[0];
    SurfacePoint gk;
    gk.vertices = {v, v, v};
    gt.topology.keypoints7.push_back(gk);
    const double x = g[0] / 20.0, y = g[1] / 20.0;
    SurfacePoint pk;  // x >= y: triangle (0, 1, 2), else (0, 2, 3)
    if (x >= y) {
      pk.vertices = {0, 1, 2};
      pk.bary = {1 - x, x - y, y};
    } else {
      pk.vertices = {0, 2, 3};
      pk.bary = {1 - y, x, y - x};
    }
    pred_topo.keypoints7.push_back(pk);
  }
  for (CdAlignment mode : {CdAlignment::kSimilarity, CdAlignment::kRigid, CdAlignment::kNone}) {
    CdOptions options;
    options.alignment = mode;
    options.symmetric = true;
    options.normal_error = true;
    const Run run = Evaluate(gt, {Frame(gt.vertices)}, pred_tris, {Frame(pred)}, pred_topo, options,
                             {"face"}, 0);
    const CdRegionResult& face = run.Region("face");
    REQUIRE(face.cd.has_value());
    CHECK(face.cd->mean < 1e-9);
    CHECK(face.cd->std < 1e-9);
    CHECK(face.symmetric_cd.value() < 1e-9);
    CHECK(face.normal_error_deg.value() < 1e-6);
    // Point-to-vertex would have given up to 50 sqrt(2) for the centre of the square.
    REQUIRE(run.result.frames[0].distances.size() == gt.vertices.size());
    CHECK(run.result.frames[0].distances[10 * 21 + 10] < 1e-9f);
  }

  // A tilted prediction (10 degrees about x through y = 50), flipped winding, no alignment:
  // every normal error is 10 degrees (sign-insensitive).
  std::vector<Eigen::Vector3f> tilted;
  const Eigen::Matrix3f r = Eigen::AngleAxisf(10 * M_PI / 180, Eigen::Vector3f::UnitX()).matrix();
  for (const auto& p : pred)
    tilted.push_back(r * (p - Eigen::Vector3f(0, 50, 0)) + Eigen::Vector3f(0, 50, 0));
  CdOptions none;
  none.alignment = CdAlignment::kNone;
  none.normal_error = true;
  const Run run = Evaluate(gt, {Frame(gt.vertices)}, {{0, 2, 1}, {0, 3, 2}}, {Frame(tilted)},
                           pred_topo, none, {"face"});
  CHECK(run.Region("face").normal_error_deg.value() == Approx(10.0).epsilon(1e-5));
  CHECK(run.result.frames[0].iterations == 0);
  // Distance of a GT point (x, y, 0) to the tilted plane: |y - 50| sin(10 deg) (no clipping:
  // the tilted square still covers every projection foot).
  CHECK(run.Region("face").cd->mean == Approx(std::sin(10 * M_PI / 180) * 2 *
                                              (5.0 * (1 + 2 + 3 + 4 + 5 + 6 + 7 + 8 + 9 + 10)) / 21)
                                           .epsilon(1e-5));
}

TEST_CASE("spheres of radius r + d against r: d under rigid alignment, ~0 under similarity") {
  const double r = 80, d = 2;
  const Head gt = MakeHead(4, r, true);
  Sim3d grow;
  grow.scale = (r + d) / r;
  const std::vector<Eigen::Vector3f> pred = Transform(grow, gt.vertices);
  CdOptions rigid;
  rigid.alignment = CdAlignment::kRigid;
  rigid.alignment_set = "region:all";
  rigid.symmetric = true;
  // The rigid keypoint fit leaves the spheres 1.7 mm off-centre; ICP's translation error shrinks
  // by ~2/3 per iteration, while msd ~ d^2 + |c|^2 / 3: the default rule (relative decrease
  // < 1e-4) stops with |c| ~ 0.2 mm. A tight tolerance shows the exact value; the default below.
  rigid.tolerance = 1e-12;
  const Run run = Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, gt.topology,
                           rigid, {"all", "face"});
  // A GT vertex is at d from the predicted vertex above it and slightly nearer to the adjacent
  // chords: d cos(theta) with theta <= ~2.5 degrees at this resolution.
  // Here ICP may also rotate the tessellation so that GT vertices sit under face centres: every
  // distance lies in [h - r, d], h the smallest distance of a predicted face plane to the centre.
  double h = INFINITY;
  for (const Triangle& t : gt.triangles) {
    const V a = pred[t[0]].cast<double>(), b = pred[t[1]].cast<double>(),
            c = pred[t[2]].cast<double>();
    h = std::min(h, std::abs((b - a).cross(c - a).normalized().dot(a)));
  }
  REQUIRE(h - r > 0.95 * d);
  const CdStats all = *run.Region("all").cd;
  CHECK(all.mean <= d * (1 + 1e-6));
  CHECK(all.mean >= (h - r) * (1 - 1e-6));
  CHECK(all.std < 0.05 * d);
  CHECK(run.Region("all").symmetric_cd.value() == Approx(d).epsilon(0.01));
  CHECK(run.result.frames[0].gt_from_pred.scale == 1.0);
  CHECK(run.result.frames[0].gt_from_pred.translation.norm() < 1e-3);
  rigid.tolerance = 1e-4;
  const Run protocol =
      Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, gt.topology, rigid, {"all"});
  // The mean is second-order in the offset: still d within 1%.
  CHECK(protocol.Region("all").cd->mean == Approx(d).epsilon(0.01));
  CHECK(protocol.result.frames[0].converged);

  CdOptions similarity;
  similarity.alignment_set = "region:all";
  const Run sim = Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, gt.topology,
                           similarity, {"all"});
  CHECK(sim.Region("all").cd->mean < 1e-4);
  CHECK(sim.result.frames[0].gt_from_pred.scale == Approx(r / (r + d)).epsilon(1e-6));
}

TEST_CASE("one region displaced 2 mm along its normals: that region ~2 mm, the others ~0") {
  const Head gt = MakeHead(4, 80, false);
  // Area-weighted vertex normals (outward for this winding).
  std::vector<V> normals(gt.vertices.size(), V::Zero());
  for (const Triangle& t : gt.triangles) {
    const V a = gt.vertices[t[0]].cast<double>(), b = gt.vertices[t[1]].cast<double>(),
            c = gt.vertices[t[2]].cast<double>();
    for (uint32_t k : t) normals[k] += (b - a).cross(c - a);
  }
  std::vector<Eigen::Vector3f> pred = gt.vertices;
  const int nose = gt.topology.RegionIndex("nose");
  for (uint32_t v : gt.topology.region_vertices[nose]) {
    pred[v] += (2 * normals[v].normalized()).cast<float>();
  }
  for (const std::string set : {"region:rest", "region:face"}) {
    CdOptions options;
    options.alignment = CdAlignment::kRigid;
    options.alignment_set = set;
    const Run run = Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, gt.topology,
                             options, {"nose", "eyes", "mouth", "ears", "rest"});
    INFO(set);
    const CdStats n = *run.Region("nose").cd;
    // Inside the region the displaced surface is a 2 mm offset; at its border the side wall of
    // the step is nearer, which only lowers the mean.
    if (set == "region:rest") {
      CHECK(n.median == Approx(2.0).margin(0.1));
      CHECK(n.mean > 1.5);
    } else {
      CHECK(n.median > 1.4);
    }
    CHECK(n.mean < 2.0);
    // Aligned on the undisplaced "rest" the others are ~0 (ICP's slow tangential convergence
    // leaves a few micrometres). Aligned on "face", which holds the displaced nose, the least
    // squares fit shifts the prediction towards the nose: the others get a few tenths.
    const double others = set == "region:rest" ? 0.01 : 0.35;
    for (const std::string region : {"eyes", "mouth", "ears", "rest"}) {
      INFO(region);
      CHECK(run.Region(region).cd->mean < others);
    }
  }
}

TEST_CASE("reflected and collinear keypoint sets are rejected naming the frame") {
  const Head gt = MakeHead(3, 80, false);
  std::vector<Eigen::Vector3f> mirrored = gt.vertices;
  for (auto& v : mirrored) v.x() = -v.x();
  CdOptions options;
  REQUIRE_THROWS_WITH(Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(mirrored)},
                               gt.topology, options, kRegions),
                      Catch::Contains("frame 000100") && Catch::Contains("reflection"));
  options.alignment = CdAlignment::kRigid;
  REQUIRE_THROWS_AS(Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(mirrored)}, gt.topology,
                             options, kRegions),
                    InputError);

  Topology line = gt.topology;
  for (int k = 0; k < 7; ++k) {
    const Triangle& f = gt.triangles[0];
    line.keypoints7[k].vertices = {f[0], f[1], f[1]};
    line.keypoints7[k].bary = {1 - k / 6.0, k / 6.0, 0};
  }
  REQUIRE_THROWS_WITH(Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(gt.vertices)}, line,
                               options, kRegions),
                      Catch::Contains("frame 000100") && Catch::Contains("collinear"));
  // Missing keypoints7 and a wrong vertex count are input errors too.
  Topology none = gt.topology;
  none.keypoints7.clear();
  REQUIRE_THROWS_WITH(Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(gt.vertices)}, none,
                               options, kRegions),
                      Catch::Contains("keypoints7"));
  std::vector<Eigen::Vector3f> short_mesh(gt.vertices.begin(), gt.vertices.end() - 1);
  REQUIRE_THROWS_AS(Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(short_mesh)},
                             gt.topology, options, kRegions),
                    InputError);
  options.alignment_set = "region:nope";
  REQUIRE_THROWS_AS(Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(gt.vertices)},
                             gt.topology, options, kRegions),
                    InputError);
}

TEST_CASE("ICP converges from 20 degrees of initial misalignment") {
  const Head gt = MakeHead(4, 80, false);
  const V axis = V(0.3, 1, 0.2).normalized();
  const Eigen::Matrix3d off = Eigen::AngleAxisd(20 * M_PI / 180, axis).toRotationMatrix();
  // The prediction is the GT mesh itself; its keypoints are the surface points nearest to the GT
  // keypoints rotated by 20 degrees about the head's centre, so the keypoint fit is ~20 degrees
  // off.
  std::vector<V> gt_d;
  for (const auto& v : gt.vertices) gt_d.push_back(v.cast<double>());
  const ClosestPointIndex index(gt_d, gt.triangles);
  // The prediction: the GT with a deterministic +-0.05 mm radial ripple, so that msd has a floor
  // and the relative-decrease rule can trigger (on an exact copy msd decays geometrically to 0).
  std::vector<Eigen::Vector3f> pred = gt.vertices;
  for (size_t i = 0; i < pred.size(); ++i) {
    pred[i] += (0.05 * std::sin(12.9898 * i) * gt.directions[i]).cast<float>();
  }
  Topology pred_topo = gt.topology;
  std::vector<V> pk, gk;
  for (int k = 0; k < 7; ++k) {
    const V g = gt.topology.keypoints7[k].Evaluate(gt.vertices);
    const ClosestPoint c = index.Query(off * g);
    pred_topo.keypoints7[k].vertices = gt.triangles[c.triangle];
    pred_topo.keypoints7[k].bary = {c.bary[0], c.bary[1], c.bary[2]};
    pk.push_back(pred_topo.keypoints7[k].Evaluate(pred));
    gk.push_back(g);
  }
  const double initial =
      RotationAngleDeg(EstimateSimilarity(pk, gk, true, "test").target_from_source.rotation);
  REQUIRE(initial > 17);
  REQUIRE(initial < 23);
  // Point-to-point ICP slides slowly along this smooth head (~0.1-0.3 degrees per iteration,
  // as NoW's does): 200 re-estimations are not enough from 20 degrees, 1000 are.
  CdOptions options;
  options.max_iterations = 1000;
  const Run run =
      Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, pred_topo, options, kRegions);
  const CdFrameResult& f = run.result.frames[0];
  INFO("iterations " << f.iterations << " msd " << f.final_msd);
  CHECK(f.converged);
  CHECK(f.iterations > 3);
  CHECK(RotationAngleDeg(f.gt_from_pred.rotation) < 0.2);
  CHECK(std::abs(f.gt_from_pred.scale - 1) < 1e-3);
  CHECK(run.Region("face").cd->mean < 0.05);
  // The flag at the cap: the run that stops at re-estimation K is converged with a cap of K
  // (the stop test of the last allowed re-estimation counts) and not with K - 1.
  options.max_iterations = f.iterations;
  const Run at_cap =
      Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, pred_topo, options, kRegions);
  CHECK(at_cap.result.frames[0].converged);
  CHECK(at_cap.result.frames[0].iterations == f.iterations);
  CHECK(at_cap.result.frames[0].final_msd == f.final_msd);
  options.max_iterations = f.iterations - 1;
  const Run below_cap =
      Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, pred_topo, options, kRegions);
  CHECK_FALSE(below_cap.result.frames[0].converged);
  CHECK(below_cap.result.frames[0].iterations == f.iterations - 1);
  // The iteration cap: with 2 re-estimations the result is not converged and is still off.
  options.max_iterations = 2;
  const Run capped =
      Evaluate(gt, {Frame(gt.vertices)}, gt.triangles, {Frame(pred)}, pred_topo, options, kRegions);
  CHECK_FALSE(capped.result.frames[0].converged);
  CHECK(capped.result.frames[0].iterations == 2);
  CHECK(capped.result.frames[0].final_msd > f.final_msd);
}

TEST_CASE("pooled statistics over frames, missing frames, frame step and null regions") {
  const double r = 80;
  const Head gt = MakeHead(3, r, true);
  Sim3d grow1, grow3;
  grow1.scale = (r + 1) / r;
  grow3.scale = (r + 3) / r;
  Topology pred_topo = gt.topology;
  // The prediction does not model the ears.
  const int ears = pred_topo.RegionIndex("ears");
  pred_topo.region_names.erase(pred_topo.region_names.begin() + ears);
  pred_topo.region_vertices.erase(pred_topo.region_vertices.begin() + ears);
  CdOptions options;
  options.alignment = CdAlignment::kRigid;
  options.alignment_set = "region:all";
  options.tolerance = 1e-12;  // see the sphere test: the exact per-frame offsets
  const std::vector<std::optional<MeshFrame>> gt_frames = {Frame(gt.vertices), Frame(gt.vertices),
                                                           Frame(gt.vertices)};
  const std::vector<std::optional<MeshFrame>> pred_frames = {
      Frame(Transform(grow1, gt.vertices)), std::nullopt, Frame(Transform(grow3, gt.vertices))};
  const Run run = Evaluate(gt, gt_frames, gt.triangles, pred_frames, pred_topo, options,
                           {"all", "ears", "cheeks"}, 2);
  REQUIRE(run.result.frames.size() == 2);
  CHECK(run.result.frames[0].frame == 0);
  CHECK(run.result.frames[1].frame == 2);
  CHECK(run.result.frames[1].frame_name == "000102");
  CHECK(run.result.skipped_frames == std::vector<int>{1});
  CHECK(run.result.frames[0].distances.empty());
  REQUIRE(run.result.frames[1].distances.size() == gt.vertices.size());
  // Pooling: the statistics of the 2V values of frames 0 and 2 together (export both frames).
  const Run run0 =
      Evaluate(gt, gt_frames, gt.triangles, pred_frames, pred_topo, options, {"all"}, 0);
  std::vector<double> values(run0.result.frames[0].distances.begin(),
                             run0.result.frames[0].distances.end());
  values.insert(values.end(), run.result.frames[1].distances.begin(),
                run.result.frames[1].distances.end());
  REQUIRE(values.size() == 2 * gt.vertices.size());
  double mean = 0, var = 0;
  for (double x : values) mean += x;
  mean /= values.size();
  for (double x : values) var += (x - mean) * (x - mean);
  var /= values.size();
  std::sort(values.begin(), values.end());
  const double median = 0.5 * (values[values.size() / 2 - 1] + values[values.size() / 2]);
  const CdStats all = *run.Region("all").cd;
  CHECK(all.count == 2 * gt.vertices.size());
  // Exported distances are floats: agreement to float precision.
  CHECK(all.mean == Approx(mean).epsilon(1e-6));
  CHECK(all.std == Approx(std::sqrt(var)).epsilon(1e-5));
  CHECK(all.median == Approx(median).epsilon(1e-6));
  // Frame 0 is ~1 mm off everywhere, frame 2 ~3 mm (less the chord sagitta, <= 0.3 mm here):
  // the pooled median falls between the two frames' values and the std is ~1.
  CHECK(values[gt.vertices.size() - 1] < 1.0001);
  CHECK(values[gt.vertices.size()] > 2.6);
  CHECK(all.std == Approx(1).epsilon(0.05));
  CHECK_FALSE(run.Region("ears").cd.has_value());
  CHECK(run.Region("ears").null_reason == "not modelled by the prediction");
  CHECK_FALSE(run.Region("cheeks").cd.has_value());
  CHECK(run.Region("cheeks").null_reason == "not defined by the GT topology");

  // With frame_step 3 only frame 0 is evaluated.
  options.frame_step = 3;
  const Run step = Evaluate(gt, gt_frames, gt.triangles, pred_frames, pred_topo, options, {"all"});
  REQUIRE(step.result.frames.size() == 1);
  double frame0 = 0;
  for (float x : run0.result.frames[0].distances) frame0 += x;
  frame0 /= gt.vertices.size();
  CHECK(step.Region("all").cd->mean == Approx(frame0).epsilon(1e-6));
  CHECK(step.Region("all").cd->mean > 0.7);
  CHECK(step.Region("all").cd->mean <= 1.0);
  CHECK(step.result.skipped_frames.empty());
}

// Frames are evaluated in parallel when there are several threads (metrics/chamfer.h,
// "Determinism"): every field must be the same bits on any thread count, and an error must be the
// first failing frame's, as in a serial loop.
TEST_CASE("a sequence's CD is the same bits on 1, 2 and 3 threads; the first bad frame is named") {
  const Head gt = MakeHead(3, 80, false);
  constexpr int kFrames = 9;
  std::vector<std::optional<MeshFrame>> gt_frames, pred_frames;
  for (int t = 0; t < kFrames; ++t) {
    gt_frames.push_back(Frame(gt.vertices));
    Sim3d s;
    s.scale = 1 + 0.01 * t;
    s.rotation = Eigen::AngleAxisd(0.05 * t, V(1, 2, 3).normalized()).toRotationMatrix();
    s.translation = V(t, -2.0 * t, 3.0 * t);
    // A non-rigid bump that differs per frame, so that ICP iterates a different number of times.
    std::vector<Eigen::Vector3f> bumped = gt.vertices;
    for (size_t i = 0; i < bumped.size(); ++i) {
      const double k = 0.3 * std::sin(0.7 * t + 0.05 * static_cast<double>(i));
      bumped[i] += (k * gt.directions[i]).cast<float>();
    }
    pred_frames.push_back(t == 4 ? std::nullopt : std::optional(Frame(Transform(s, bumped))));
  }
  const auto run = [&](const std::vector<std::optional<MeshFrame>>& pred, int threads) {
    const InMemoryFrameSource gt_source(gt.triangles, gt_frames);
    const InMemoryFrameSource pred_source(gt.triangles, pred);
    CdInput input;
    input.gt = &gt_source;
    input.pred = &pred_source;
    input.gt_topology = &gt.topology;
    input.pred_topology = &gt.topology;
    input.regions = kRegions;
    input.export_frame = 6;
    CdOptions options;
    options.num_threads = threads;
    return ComputeCdSequence(input, options);
  };
  const CdSequenceResult one = run(pred_frames, 1);
  REQUIRE(one.frames.size() == kFrames - 1);
  CHECK(one.skipped_frames == std::vector<int>{4});
  std::set<int> iteration_counts;
  for (const CdFrameResult& f : one.frames) iteration_counts.insert(f.iterations);
  CHECK(iteration_counts.size() > 2);
  for (const int threads : {2, 3}) {
    INFO("threads " << threads);
    const CdSequenceResult other = run(pred_frames, threads);
    REQUIRE(other.frames.size() == one.frames.size());
    for (size_t i = 0; i < one.frames.size(); ++i) {
      const CdFrameResult& a = one.frames[i];
      const CdFrameResult& b = other.frames[i];
      CHECK(a.frame == b.frame);
      CHECK(a.iterations == b.iterations);
      CHECK(a.converged == b.converged);
      CHECK(a.final_msd == b.final_msd);
      CHECK(a.gt_from_pred.scale == b.gt_from_pred.scale);
      CHECK(a.gt_from_pred.rotation == b.gt_from_pred.rotation);
      CHECK(a.gt_from_pred.translation == b.gt_from_pred.translation);
      CHECK(a.distances == b.distances);
    }
    CHECK(other.skipped_frames == one.skipped_frames);
    for (size_t r = 0; r < one.regions.size(); ++r) {
      REQUIRE(one.regions[r].cd.has_value() == other.regions[r].cd.has_value());
      if (!one.regions[r].cd) continue;
      CHECK(one.regions[r].cd->mean == other.regions[r].cd->mean);
      CHECK(one.regions[r].cd->median == other.regions[r].cd->median);
      CHECK(one.regions[r].cd->std == other.regions[r].cd->std);
      CHECK(one.regions[r].cd->count == other.regions[r].cd->count);
    }
  }
  // Frames 3 and 7 collapse to a point: the keypoint fit fails; frame 3 is named, whatever the
  // thread count.
  std::vector<std::optional<MeshFrame>> broken = pred_frames;
  for (const int t : {3, 7}) {
    broken[t] = Frame(std::vector<Eigen::Vector3f>(gt.vertices.size(), Eigen::Vector3f(1, 2, 3)));
  }
  std::string serial;
  try {
    run(broken, 1);
  } catch (const InputError& e) {
    serial = e.what();
  }
  REQUIRE_THAT(serial, Catch::Contains("frame 000003"));
  for (const int threads : {2, 3}) {
    INFO("threads " << threads);
    REQUIRE_THROWS_WITH(run(broken, threads), serial);
  }
}

TEST_CASE("NoW crop centre and radius") {
  // L0 = (-40, 0, 0), L3 = (40, 0, 0), L1 = (-10, 0, 0), L2 = (10, 0, 0), L4 = (0, -30, 0):
  // m = 0, centre = L4 + 0.3 (m - L4) = (0, -21, 0), radius = 1.4 (80 + 30) / 2 = 77.
  const std::vector<V> l = {{-40, 0, 0}, {-10, 0, 0},   {10, 0, 0},  {40, 0, 0},
                            {0, -30, 0}, {-20, -50, 0}, {20, -50, 0}};
  const std::vector<Eigen::Vector3f> v = {
      {0, -21 + 76.99f, 0}, {0, -21 + 77.01f, 0}, {0, -21, -76.9f}, {77.1f, -21, 0}, {0, -21, 0}};
  CHECK(NowCropVertices(v, l) == std::vector<uint32_t>{0, 2, 4});
}

TEST_CASE("only reported vertices are queried: the same statistics, every distance when exported") {
  const Head gt = MakeHead(4, 80, false);
  Sim3d move;
  move.scale = 1.1;
  move.rotation = Eigen::AngleAxisd(0.3, V(1, 2, 3).normalized()).toRotationMatrix();
  move.translation = V(5, -3, 40);
  std::vector<Eigen::Vector3f> pred = Transform(move, gt.vertices);
  for (size_t i = 0; i < pred.size(); ++i) pred[i].x() += 0.3f * std::sin(0.7f * i);
  const std::vector<std::optional<MeshFrame>> gt_frames = {Frame(gt.vertices), Frame(gt.vertices)};
  const std::vector<std::optional<MeshFrame>> pred_frames = {Frame(pred), Frame(pred)};
  const CdOptions options;  // similarity, alignment set "region:face"
  // "ears" lies outside the alignment set: its distances come from the post-ICP queries that are
  // now limited to reported vertices.
  const Run ears_only =
      Evaluate(gt, gt_frames, gt.triangles, pred_frames, gt.topology, options, {"ears"});
  const Run everything = Evaluate(gt, gt_frames, gt.triangles, pred_frames, gt.topology, options,
                                  {"ears", "all"}, /*export_frame=*/1);
  const CdStats a = *ears_only.Region("ears").cd, b = *everything.Region("ears").cd;
  CHECK(a.mean == b.mean);
  CHECK(a.median == b.median);
  CHECK(a.std == b.std);
  CHECK(a.mean > 0.05);  // a real error, not an empty pool
  const auto& exported = everything.result.frames.at(1).distances;
  REQUIRE(exported.size() == gt.vertices.size());
  for (float d : exported) REQUIRE(std::isfinite(d));
  // Without "all", the export frame still has every vertex's distance.
  const Run exported_ears = Evaluate(gt, gt_frames, gt.triangles, pred_frames, gt.topology, options,
                                     {"ears"}, /*export_frame=*/0);
  const auto& d0 = exported_ears.result.frames.at(0).distances;
  REQUIRE(d0.size() == gt.vertices.size());
  for (size_t i = 0; i < d0.size(); ++i) REQUIRE(d0[i] == exported[i]);
}

TEST_CASE("per-vertex error PLY export") {
  const std::vector<Eigen::Vector3f> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  const std::vector<Triangle> t = {{0, 1, 2}, {1, 3, 2}};
  const std::vector<float> e = {0, 0.5f, 2, NAN};
  const std::string path = std::string(SSME_BINARY_DIR) + "/chamfer_test_error.ply";
  WriteErrorPly(path, v, t, e, 1.0);
  std::ifstream in(path, std::ios::binary);
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t end = data.find("end_header\n");
  REQUIRE(end != std::string::npos);
  const std::string header = data.substr(0, end);
  CHECK(header.find("format binary_little_endian 1.0") != std::string::npos);
  CHECK(header.find("element vertex 4\n") != std::string::npos);
  CHECK(header.find("property float error\n") != std::string::npos);
  CHECK(header.find("element face 2\n") != std::string::npos);
  const char* body = data.data() + end + 11;
  REQUIRE(data.size() == end + 11 + 4 * 19 + 2 * 13);
  uint8_t rgb[4][3];
  for (int i = 0; i < 4; ++i) {
    float rec[4];
    std::memcpy(rec, body + 19 * i, 16);
    std::memcpy(rgb[i], body + 19 * i + 16, 3);
    CHECK(rec[0] == v[i].x());
    CHECK(rec[1] == v[i].y());
    if (std::isnan(e[i])) {
      CHECK(std::isnan(rec[3]));
    } else {
      CHECK(rec[3] == e[i]);
    }
  }
  // TURBO endpoints: 0 -> (48, 18, 59), >= color_max -> (122, 4, 3); NaN -> grey.
  CHECK(std::abs(rgb[0][0] - 48) <= 1);
  CHECK(std::abs(rgb[0][2] - 59) <= 1);
  CHECK(std::abs(rgb[2][0] - 122) <= 1);
  CHECK(std::abs(rgb[2][1] - 4) <= 1);
  CHECK((rgb[3][0] == 128 && rgb[3][1] == 128 && rgb[3][2] == 128));
  uint32_t face[3];
  CHECK(static_cast<uint8_t>(body[4 * 19 + 13]) == 3);
  std::memcpy(face, body + 4 * 19 + 14, 12);
  CHECK(face[0] == 1);
  CHECK(face[1] == 3);
  CHECK(face[2] == 2);
  REQUIRE_THROWS_AS(WriteErrorPly(path, v, t, {1, 2}), InputError);
}

}  // namespace
}  // namespace ssme

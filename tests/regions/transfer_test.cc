// Label transfer onto new topologies (regions/topology_transfer.h): the pieces (a known
// similarity is recovered, the reference onto itself is exact, bad inputs are InputErrors), and
// the measurement on the synthetic FLAME-like and BFM-like topologies, whose shipped labels are
// known: per-region IoU and keypoint error of the transfer from the synthetic GT reference, with
// given keypoints and automatic, each target under a random similarity; with extra geometry
// around the face; under a deformation no similarity fits. The [measurement] cases register
// whole meshes several times (about 10 s in release); the sanitizer run in CI leaves them out.

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "core/error.h"
#include "io/dataset_json.h"
#include "regions/topology_transfer.h"
#include "synthetic/face_model.h"

namespace ssme {
namespace {

TriangleMesh MeshOf(const synthetic::FaceModel& model) {
  TriangleMesh mesh;
  for (const Eigen::Vector3d& p : model.rest) mesh.vertices.push_back(p.cast<float>());
  mesh.triangles = model.triangles;
  return mesh;
}

TriangleMesh Transformed(const TriangleMesh& mesh, const Sim3d& T) {
  TriangleMesh out = mesh;
  for (Eigen::Vector3f& v : out.vertices) v = (T * v.cast<double>()).cast<float>();
  return out;
}

// A similarity with a rotation from a seeded unit quaternion.
Sim3d RandomSimilarity(uint64_t seed, double scale) {
  uint64_t state = seed;
  auto uniform = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53 * 2 - 1;
  };
  Eigen::Quaterniond q(uniform(), uniform(), uniform(), uniform());
  q.normalize();
  Sim3d T;
  T.scale = scale;
  T.rotation = q.toRotationMatrix();
  T.translation = Eigen::Vector3d(uniform(), uniform(), uniform()) * 300 * scale;
  return T;
}

double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

std::vector<uint32_t> RegionOf(const Topology& t, const std::string& name) {
  const int r = t.RegionIndex(name);
  return r < 0 ? std::vector<uint32_t>{} : t.region_vertices[r];
}

std::vector<uint32_t> KeypointVertices(const Topology& t) {
  std::vector<uint32_t> ids;
  for (const SurfacePoint& p : t.keypoints7) ids.push_back(p.vertices[0]);
  return ids;
}

struct Measured {
  std::vector<std::pair<std::string, double>> iou;
  double keypoint_max_mm = 0, keypoint_mean_mm = 0;
  double seconds = 0;
  TransferReport report;
};

// Transfers the GT reference onto the mesh (`rest`, `triangles`) under the similarity T and
// compares with the shipped descriptor; keypoint errors are measured on `rest`, in mm.
Measured Measure(const synthetic::FaceModel& reference, const std::vector<Eigen::Vector3d>& rest,
                 const std::vector<Triangle>& triangles, const Topology& shipped, const Sim3d& T,
                 bool given_keypoints, bool non_rigid = true) {
  TransferOptions options;
  options.name = shipped.name + "_transferred";
  if (given_keypoints) options.target_keypoints = KeypointVertices(shipped);
  if (!non_rigid) options.stiffness.clear();
  TriangleMesh target;
  for (const Eigen::Vector3d& p : rest) target.vertices.push_back((T * p).cast<float>());
  target.triangles = triangles;
  const auto start = std::chrono::steady_clock::now();
  const TransferResult result =
      TransferTopology(MeshOf(reference), reference.topology, target, options, "target");
  Measured m;
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m.report = result.report;
  for (const std::string& region : shipped.region_names) {
    m.iou.push_back(
        {region, VertexSetIoU(RegionOf(result.topology, region), RegionOf(shipped, region))});
  }
  // A region the target lacks (ears on the BFM-like mesh) must not appear.
  for (const std::string& region : result.topology.region_names) {
    if (!shipped.HasRegion(region)) m.iou.push_back({region + " (not shipped)", 0.0});
  }
  REQUIRE(result.report.projected_keypoints.size() == 7);
  for (int k = 0; k < 7; ++k) {
    const double e =
        (result.report.projected_keypoints[k].Evaluate(rest) - shipped.keypoints7[k].Evaluate(rest))
            .norm();
    m.keypoint_max_mm = std::max(m.keypoint_max_mm, e);
    m.keypoint_mean_mm += e / 7;
  }
  if (given_keypoints) {
    CHECK(KeypointVertices(result.topology) == KeypointVertices(shipped));
  } else {
    CHECK(result.topology.keypoints7.size() == 7);
  }
  CHECK(result.topology.num_vertices == rest.size());
  return m;
}

Measured Measure(const synthetic::FaceModel& reference, const synthetic::FaceModel& model,
                 const Topology& shipped, const Sim3d& T, bool given_keypoints) {
  return Measure(reference, model.rest, model.triangles, shipped, T, given_keypoints);
}

double IoUOf(const Measured& m, const std::string& region) {
  for (const auto& [name, iou] : m.iou) {
    if (name == region) return iou;
  }
  return 0;
}

std::string Describe(const std::string& what, const Measured& m) {
  std::string line = fmt::format("{:<36}", what);
  for (const auto& [region, iou] : m.iou) line += fmt::format(" {} {:.3f}", region, iou);
  line += fmt::format(
      " | keypoints mean {:.2f} max {:.2f} mm | align rms {:.3g}, {} starts, "
      "{} ICP it.; NICP {} nodes, {} steps, {} solves, rms {:.3g}, matched "
      "{:.2f} | {:.1f} s",
      m.keypoint_mean_mm, m.keypoint_max_mm, m.report.alignment_rms, m.report.alignment_starts,
      m.report.alignment_iterations, m.report.nicp_nodes, m.report.nicp_steps, m.report.nicp_solves,
      m.report.registration_rms, m.report.nicp_inlier_fraction, m.seconds);
  return line;
}

// Extends the mesh's longest boundary loop (the face's outline) by `rings` rings of `step`
// outwards and bending backwards, like the scalp and neck of a head mesh around a face.
void ExtendOutline(int rings, double step, std::vector<Eigen::Vector3d>* vertices,
                   std::vector<Triangle>* triangles) {
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (const Triangle& t : *triangles) {
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
  }
  std::map<uint32_t, uint32_t> next;  // along the boundary, in the triangles' winding
  for (const Triangle& t : *triangles) {
    for (int k = 0; k < 3; ++k) {
      if (uses[std::minmax(t[k], t[(k + 1) % 3])] == 1) next[t[k]] = t[(k + 1) % 3];
    }
  }
  std::set<uint32_t> seen;
  std::vector<uint32_t> outline;
  for (const auto& [start, unused] : next) {
    std::vector<uint32_t> loop;
    for (uint32_t v = start; !seen.count(v) && next.count(v); v = next[v]) {
      seen.insert(v);
      loop.push_back(v);
    }
    if (loop.size() > outline.size()) outline = loop;
  }
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (uint32_t v : outline) centre += (*vertices)[v];
  centre /= static_cast<double>(outline.size());
  std::vector<uint32_t> previous = outline;
  for (int r = 1; r <= rings; ++r) {
    std::vector<uint32_t> ring;
    for (uint32_t v : previous) {
      Eigen::Vector3d out = (*vertices)[v] - centre;
      out.z() = 0;
      const Eigen::Vector3d direction =
          (out.normalized() + Eigen::Vector3d(0, 0, -0.25 * r)).normalized();
      ring.push_back(static_cast<uint32_t>(vertices->size()));
      vertices->push_back((*vertices)[v] + step * direction);
    }
    const size_t n = outline.size();
    for (size_t i = 0; i < n; ++i) {
      const uint32_t a = previous[i], b = previous[(i + 1) % n];
      const uint32_t c = ring[(i + 1) % n], d = ring[i];
      triangles->push_back({a, d, b});
      triangles->push_back({b, d, c});
    }
    previous = ring;
  }
}

const synthetic::FaceModel& Reference() {
  static const synthetic::FaceModel model = synthetic::BuildGtModel();
  return model;
}

TEST_CASE("a known similarity of the reference is recovered without keypoints",
          "[regions][transfer]") {
  const TriangleMesh ref = MeshOf(Reference());
  const Sim3d T = RandomSimilarity(7, 0.001);  // mm -> m, as FLAME meshes are
  const SurfaceAlignment a = AlignAutomatically(ref, Transformed(ref, T), "target");
  CHECK(a.starts == 48);
  CHECK(a.target_from_reference.scale == Approx(T.scale).epsilon(1e-3));
  CHECK(RotationAngle(a.target_from_reference.rotation, T.rotation) < 2e-3);
  CHECK((a.target_from_reference.translation - T.translation).norm() < 0.05 * T.scale);
  CHECK(a.rms < 0.05 * T.scale);
}

TEST_CASE("a known rigid transform is recovered from keypoints", "[regions][transfer]") {
  const TriangleMesh ref = MeshOf(Reference());
  const Sim3d T = RandomSimilarity(11, 1.0);
  std::vector<Eigen::Vector3d> from, to;
  for (const SurfacePoint& p : Reference().topology.keypoints7) {
    from.push_back(p.Evaluate(Reference().rest));
    to.push_back(T * from.back());
  }
  const SurfaceAlignment a = AlignByKeypoints(ref, Transformed(ref, T), from, to, "target");
  CHECK(a.target_from_reference.scale == Approx(1).epsilon(1e-4));
  CHECK(RotationAngle(a.target_from_reference.rotation, T.rotation) < 1e-4);
  CHECK((a.target_from_reference.translation - T.translation).norm() < 0.01);
}

TEST_CASE("transfer onto the reference itself is exact", "[regions][transfer]") {
  const synthetic::FaceModel& ref = Reference();
  for (bool given : {true, false}) {
    const Measured m = Measure(ref, ref, ref.topology, RandomSimilarity(3, 2.5), given);
    INFO(Describe(given ? "reference, given keypoints" : "reference, automatic", m));
    for (const auto& [region, iou] : m.iou) CHECK(iou == 1.0);
    CHECK(m.keypoint_max_mm < 1e-3);
  }
}

TEST_CASE("VertexSetIoU", "[regions][transfer]") {
  CHECK(VertexSetIoU({1, 2, 3}, {2, 3, 4}) == Approx(0.5));
  CHECK(VertexSetIoU({1, 1, 2}, {2, 1}) == 1.0);
  CHECK(VertexSetIoU({}, {}) == 1.0);
  CHECK(VertexSetIoU({1}, {}) == 0.0);
}

TEST_CASE("bad targets and keypoints are input errors naming the file", "[regions][transfer]") {
  const synthetic::FaceModel& ref = Reference();
  const synthetic::FaceModel bfm = synthetic::BuildBfmLikeModel();
  const TriangleMesh target = MeshOf(bfm);
  auto transfer = [&](const TriangleMesh& mesh, std::vector<uint32_t> keypoints) {
    TransferOptions options;
    options.name = "t";
    options.target_keypoints = std::move(keypoints);
    options.stiffness.clear();
    return TransferTopology(MeshOf(ref), ref.topology, mesh, options, "neutral.obj");
  };
  const std::vector<uint32_t> good = KeypointVertices(bfm.topology);
  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH(transfer(target, {1, 2, 3}), Contains("neutral.obj") && Contains("7 needed"));
  CHECK_THROWS_WITH(transfer(target, {33, 133, 362, 263, 2, 61, 4000}),
                    Contains("neutral.obj") && Contains("vertex 4000"));
  CHECK_THROWS_WITH(transfer(target, {33, 133, 362, 263, 2, 61, 33}),
                    Contains("neutral.obj") && Contains("same vertex"));
  // Left and right swapped: a mirror image of the reference's layout.
  CHECK_THROWS_WITH(transfer(target, {263, 362, 133, 33, 2, 291, 61}), Contains("neutral.obj"));
  // Eye corners and mouth corners exchanged: no similarity fits.
  CHECK_THROWS_WITH(transfer(target, {61, 133, 362, 291, 2, 33, 263}),
                    Contains("neutral.obj") && Contains("NoW order"));
  TriangleMesh no_triangles = target;
  no_triangles.triangles.clear();
  CHECK_THROWS_WITH(transfer(no_triangles, good),
                    Contains("neutral.obj") && Contains("no triangles"));
  TriangleMesh line = target;
  for (size_t i = 0; i < line.vertices.size(); ++i) {
    line.vertices[i] = Eigen::Vector3f(static_cast<float>(i), 0, 0);
  }
  CHECK_THROWS_WITH(transfer(line, {}), Contains("neutral.obj") && Contains("degenerate"));
  TriangleMesh bad_index = target;
  bad_index.triangles[5][1] = 100000;
  CHECK_THROWS_WITH(transfer(bad_index, good), Contains("neutral.obj") && Contains("triangle 5"));
  CHECK_NOTHROW(transfer(target, good));
}

TEST_CASE("measurement: transfer onto the FLAME-like and BFM-like topologies",
          "[regions][transfer][measurement]") {
  const synthetic::FaceModel& ref = Reference();
  struct Case {
    synthetic::FaceModel model;
    Topology shipped;
    Sim3d T;
  };
  const Case cases[] = {
      {synthetic::BuildFlameLikeModel(),
       ReadTopologyJson(SSME_SOURCE_DIR "/regions/synthetic_flame_like.json"),
       RandomSimilarity(101, 0.001)},
      {synthetic::BuildBfmLikeModel(),
       ReadTopologyJson(SSME_SOURCE_DIR "/regions/synthetic_bfm_like.json"),
       RandomSimilarity(202, 3.7)},
  };
  for (const Case& c : cases) {
    for (bool given : {true, false}) {
      const Measured m = Measure(ref, c.model, c.shipped, c.T, given);
      const std::string line = Describe(
          fmt::format("{}, {}", c.model.topology.name, given ? "given keypoints" : "automatic"), m);
      fmt::print("{}\n", line);
      INFO(line);
      for (const auto& [region, iou] : m.iou) CHECK(iou >= (given ? 0.9 : 0.85));
      if (given) CHECK(m.keypoint_max_mm <= 2.0);
    }
  }
}

// A target covering more than the reference (a FLAME head around the face): the automatic
// alignment still finds the face, and the parts beyond the reference get no region.
TEST_CASE("parts of the target beyond the reference stay unlabelled",
          "[regions][transfer][measurement]") {
  const synthetic::FaceModel model = synthetic::BuildFlameLikeModel();
  std::vector<Eigen::Vector3d> vertices = model.rest;
  std::vector<Triangle> triangles = model.triangles;
  ExtendOutline(8, 5.0, &vertices, &triangles);  // 40 mm of scalp and neck
  Topology shipped = model.topology;
  shipped.num_vertices = static_cast<uint32_t>(vertices.size());
  const Measured m =
      Measure(Reference(), vertices, triangles, shipped, RandomSimilarity(404, 0.001),
              /*given_keypoints=*/false);
  fmt::print("{}\n", Describe("FLAME-like + 40 mm outline, automatic", m));
  INFO(Describe("FLAME-like + 40 mm outline, automatic", m));
  for (const auto& [region, iou] : m.iou) CHECK(iou >= 0.95);
  CHECK(m.keypoint_max_mm <= 2.0);
  CHECK(m.report.unlabelled_vertices >= vertices.size() - model.rest.size() - 288);  // 1 ring
}

// The FLAME-like mesh 12% wider, 7% shorter, the brows curved and an 8 mm bump over nose and
// upper lip: a shape no similarity fits, where the non-rigid step must do the work. Its labels
// are the shipped ones (the deformation moves the vertices, not their meaning).
TEST_CASE("the non-rigid step follows a deformed target", "[regions][transfer][measurement]") {
  const synthetic::FaceModel model = synthetic::BuildFlameLikeModel();
  std::vector<Eigen::Vector3d> deformed;
  for (const Eigen::Vector3d& p : model.rest) {
    const double bump = 8 * std::exp(-(p.x() * p.x() + (p.y() + 10) * (p.y() + 10)) / 1250.0);
    deformed.emplace_back(1.12 * p.x(), 0.93 * p.y() + 0.0015 * p.x() * p.x(), p.z() + bump);
  }
  const Sim3d T = RandomSimilarity(303, 1.0);
  const Measured rigid = Measure(Reference(), deformed, model.triangles, model.topology, T,
                                 /*given_keypoints=*/true, /*non_rigid=*/false);
  const Measured full =
      Measure(Reference(), deformed, model.triangles, model.topology, T, /*given_keypoints=*/true);
  fmt::print("{}\n{}\n", Describe("deformed FLAME-like, similarity only", rigid),
             Describe("deformed FLAME-like, with NICP", full));
  INFO(Describe("similarity only", rigid));
  INFO(Describe("with NICP", full));
  for (const char* region : {"face", "eyes", "nose", "ears"}) CHECK(IoUOf(full, region) >= 0.85);
  CHECK(IoUOf(full, "eyes") > IoUOf(rigid, "eyes") + 0.1);
  CHECK(IoUOf(full, "mouth") > IoUOf(rigid, "mouth") + 0.3);
  CHECK(full.keypoint_max_mm <= 2.0);
  CHECK(full.keypoint_max_mm < 0.5 * rigid.keypoint_max_mm);
}

}  // namespace
}  // namespace ssme

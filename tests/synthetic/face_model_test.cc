// The synthetic topologies: sizes, regions, NoW keypoints in the right order, Loop subdivision on a
// known case, the embedded canonical mesh against the committed OBJ, and the committed descriptors
// in regions/ against what the generator builds.

#include "synthetic/face_model.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <set>

#include "io/dataset_json.h"
#include "io/file_io.h"
#include "io/mesh_io.h"
#include "synthetic/canonical_face.h"

namespace ssme::synthetic {
namespace {

std::set<uint32_t> Region(const Topology& t, const std::string& name) {
  const int r = t.RegionIndex(name);
  REQUIRE(r >= 0);
  return {t.region_vertices[r].begin(), t.region_vertices[r].end()};
}

TriangleMesh ToTriangleMeshForTest(const FaceModel& m) {
  TriangleMesh mesh;
  for (const Eigen::Vector3d& p : m.rest) mesh.vertices.push_back(p.cast<float>());
  mesh.triangles = m.triangles;
  return mesh;
}

TEST_CASE("the embedded canonical mesh is the committed OBJ", "[synthetic]") {
  const TriangleMesh obj = ReadObj(SSME_SOURCE_DIR "/synthetic/mediapipe/canonical_face.obj");
  const TriangleMesh mesh = CanonicalMesh();
  REQUIRE(obj.NumVertices() == 468);
  REQUIRE(obj.NumTriangles() == 898);
  REQUIRE(mesh.NumVertices() == 468);
  for (size_t i = 0; i < 468; ++i) CHECK(obj.vertices[i] == mesh.vertices[i]);
  for (size_t f = 0; f < 898; ++f) CHECK(obj.triangles[f] == mesh.triangles[f]);
  // The model's scale: about 15 cm wide, 18 cm tall (mm).
  Eigen::Vector3f lo, hi;
  ComputeBounds(mesh.vertices, &lo, &hi);
  CHECK(hi.x() - lo.x() == Approx(154.86).margin(0.1));
  CHECK(hi.y() - lo.y() == Approx(176.65).margin(0.1));
  CHECK(lo.x() == -hi.x());  // symmetric about x = 0
}

TEST_CASE("the embedded landmark groups are the committed landmark_groups.json", "[synthetic]") {
  const auto json = nlohmann::json::parse(
      ReadFileToString(SSME_SOURCE_DIR "/synthetic/mediapipe/landmark_groups.json"));
  CHECK(json.at("FACEMESH_LIPS").get<std::vector<uint32_t>>() == kFacemeshLips);
  CHECK(json.at("FACEMESH_LEFT_EYE").get<std::vector<uint32_t>>() == kFacemeshLeftEye);
  CHECK(json.at("FACEMESH_RIGHT_EYE").get<std::vector<uint32_t>>() == kFacemeshRightEye);
  CHECK(json.at("FACEMESH_LEFT_EYEBROW").get<std::vector<uint32_t>>() == kFacemeshLeftEyebrow);
  CHECK(json.at("FACEMESH_RIGHT_EYEBROW").get<std::vector<uint32_t>>() == kFacemeshRightEyebrow);
  CHECK(json.at("FACEMESH_FACE_OVAL").get<std::vector<uint32_t>>() == kFacemeshFaceOval);
  // MediaPipe's RIGHT_EYE is the subject's right: the eye corners 33 and 133 at negative x.
  const TriangleMesh mesh = CanonicalMesh();
  for (uint32_t v : kFacemeshRightEye) CHECK(mesh.vertices[v].x() < 0);
  for (uint32_t v : kFacemeshLeftEye) CHECK(mesh.vertices[v].x() > 0);
  CHECK(std::count(kFacemeshRightEye.begin(), kFacemeshRightEye.end(), 33u) == 1);
  CHECK(std::count(kFacemeshLips.begin(), kFacemeshLips.end(), 61u) == 1);
  CHECK(std::count(kFacemeshLips.begin(), kFacemeshLips.end(), 291u) == 1);
  // The face oval is the mask's boundary: 36 vertices, 36 boundary edges.
  CHECK(kFacemeshFaceOval.size() == 36);
}

TEST_CASE("Loop subdivision of one triangle and of a closed tetrahedron", "[synthetic]") {
  const std::vector<Eigen::Vector3d> v = {{0, 0, 0}, {4, 0, 0}, {0, 4, 0}};
  std::vector<Eigen::Vector3d> out;
  std::vector<Triangle> tris;
  std::vector<std::vector<uint32_t>> parents;
  LoopSubdivide(v, {{0, 1, 2}}, &out, &tris, &parents);
  REQUIRE(out.size() == 6);
  REQUIRE(tris.size() == 4);
  // Boundary rules: even 3/4 v + 1/8 (b0 + b1); odd midpoints.
  CHECK((out[0] - Eigen::Vector3d(0.5, 0.5, 0)).norm() < 1e-12);
  CHECK((out[1] - Eigen::Vector3d(3, 0.5, 0)).norm() < 1e-12);
  CHECK((out[3] - Eigen::Vector3d(2, 0, 0)).norm() < 1e-12);  // edge 0-1 is the first new vertex
  CHECK(parents[3] == std::vector<uint32_t>{0, 1});
  CHECK(parents[1] == std::vector<uint32_t>{1});

  // Tetrahedron: interior rules, valence 3 -> beta 3/16; odd 3/8 (a + b) + 1/8 (c + d).
  const std::vector<Eigen::Vector3d> t = {{0, 0, 0}, {8, 0, 0}, {0, 8, 0}, {0, 0, 8}};
  const std::vector<Triangle> faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  LoopSubdivide(t, faces, &out, &tris, &parents);
  REQUIRE(out.size() == 10);
  REQUIRE(tris.size() == 16);
  // v0 = (1 - 3 * 3/16) * 0 + 3/16 * ((8,0,0) + (0,8,0) + (0,0,8)).
  CHECK((out[0] - Eigen::Vector3d(1.5, 1.5, 1.5)).norm() < 1e-12);
  // Edge (0, 2), opposite 1 and 3: 3/8 (0,8,0) + 1/8 ((8,0,0) + (0,0,8)).
  CHECK((out[4] - Eigen::Vector3d(1, 3, 1)).norm() < 1e-12);
}

TEST_CASE("topology sizes and regions", "[synthetic]") {
  const FaceModel gt = BuildGtModel(), bfm = BuildBfmLikeModel(), flame = BuildFlameLikeModel();
  CHECK(gt.rest.size() == 7152 + 2 * 21 * 11);
  CHECK(gt.triangles.size() == 14080 + 2 * 2 * 20 * 10);
  CHECK(bfm.rest.size() == 468);
  CHECK(bfm.triangles.size() == 898 - 18);  // the inner-lip strip is removed (open mouth)
  CHECK(flame.rest.size() == 1816 + 3520 + 2 * 15 * 8);
  CHECK(flame.triangles.size() == 3 * 3520 + 2 * 2 * 14 * 7);
  for (const FaceModel* m : {&gt, &bfm, &flame}) {
    INFO(m->topology.name);
    CHECK(m->topology.num_vertices == m->rest.size());
    ValidateMesh(ToTriangleMeshForTest(*m), m->topology.name);
    for (const std::string r : {"face", "eyes", "nose", "mouth"}) CHECK(m->topology.HasRegion(r));
    const auto face = Region(m->topology, "face");
    for (const std::string r : {"eyes", "nose", "mouth"}) {
      const auto sub = Region(m->topology, r);
      CHECK(sub.size() > 10);
      for (uint32_t v : sub) CHECK(face.count(v) == 1);  // subregions of the face
    }
    // Eyes, nose and mouth are disjoint.
    const auto eyes = Region(m->topology, "eyes"), nose = Region(m->topology, "nose"),
               mouth = Region(m->topology, "mouth");
    for (uint32_t v : nose) CHECK((eyes.count(v) == 0 && mouth.count(v) == 0));
    for (uint32_t v : eyes) CHECK(mouth.count(v) == 0);
  }
  CHECK_FALSE(bfm.topology.HasRegion("ears"));
  REQUIRE(gt.topology.HasRegion("ears"));
  REQUIRE(flame.topology.HasRegion("ears"));
  const auto ears = Region(gt.topology, "ears");
  CHECK(ears.size() == 2 * 21 * 11);
  for (uint32_t v : ears) {
    CHECK(Region(gt.topology, "face").count(v) == 0);
    CHECK(std::abs(gt.rest[v].x()) > 70);  // at the sides of the head
    CHECK(gt.rest[v].z() < -15);           // behind the face
  }
  // The nose region holds the nose tip (vertex 4) and the bridge (6), the mouth the lip midpoints.
  CHECK(Region(gt.topology, "nose").count(4) == 1);
  CHECK(Region(gt.topology, "nose").count(6) == 1);
  CHECK(Region(gt.topology, "mouth").count(0) == 1);
  CHECK(Region(gt.topology, "mouth").count(17) == 1);
  CHECK(Region(gt.topology, "eyes").count(159) == 1);
  REQUIRE(gt.topology.triangles.has_value());
  CHECK(*gt.topology.triangles == gt.triangles);
}

TEST_CASE("NoW keypoints are in protocol 3.1 order on every topology", "[synthetic]") {
  for (const FaceModel& m : {BuildGtModel(), BuildBfmLikeModel(), BuildFlameLikeModel()}) {
    INFO(m.topology.name);
    REQUIRE(m.topology.keypoints7.size() == 7);
    std::vector<Eigen::Vector3d> k;
    for (const SurfacePoint& p : m.topology.keypoints7) k.push_back(p.Evaluate(m.rest));
    // x points to the subject's left: the subject's right eye is at negative x.
    CHECK(k[0].x() < k[1].x());  // right-eye outer is further right than right-eye inner
    CHECK(k[1].x() < 0);
    CHECK(k[2].x() > 0);
    CHECK(k[2].x() < k[3].x());
    for (int i = 1; i < 7; ++i) CHECK(k[0].x() <= k[i].x());  // the most negative x
    CHECK(std::abs(k[4].x()) < 1e-9);                         // subnasale on the midline
    CHECK(k[5].x() < 0);
    CHECK(k[6].x() > 0);
    // Vertical order: eyes above the subnasale above the mouth corners.
    for (int i = 0; i < 4; ++i) CHECK(k[i].y() > k[4].y() + 30);
    CHECK(k[4].y() > k[5].y() + 15);
    CHECK(k[5].y() == Approx(k[6].y()));
    // Symmetry of the pairs.
    CHECK(k[0].x() == Approx(-k[3].x()));
    CHECK(k[1].x() == Approx(-k[2].x()));
    CHECK(k[5].x() == Approx(-k[6].x()));
  }
  // Subnasale: the sharpest bend of the canonical midline profile between the columella below
  // the nose tip and the upper lip: vertices 19, 94, 2, 164, 0 from top to bottom.
  const TriangleMesh c = CanonicalMesh();
  const std::vector<uint32_t> profile = {19, 94, 2, 164, 0};
  double best = 0;
  uint32_t best_vertex = 0;
  for (size_t i = 1; i + 1 < profile.size(); ++i) {
    const Eigen::Vector2f a(c.vertices[profile[i - 1]].y(), c.vertices[profile[i - 1]].z());
    const Eigen::Vector2f b(c.vertices[profile[i]].y(), c.vertices[profile[i]].z());
    const Eigen::Vector2f d(c.vertices[profile[i + 1]].y(), c.vertices[profile[i + 1]].z());
    const float turn =
        std::acos(std::clamp((b - a).normalized().dot((d - b).normalized()), -1.f, 1.f));
    if (turn > best) {
      best = turn;
      best_vertex = profile[i];
    }
  }
  CHECK(best_vertex == kKeypointVertices[4]);
}

TEST_CASE("committed descriptors in regions/ match the generator", "[synthetic]") {
  for (const FaceModel& m : {BuildGtModel(), BuildBfmLikeModel(), BuildFlameLikeModel()}) {
    INFO(m.topology.name);
    const Topology t =
        ReadTopologyJson(std::string(SSME_SOURCE_DIR "/regions/") + m.topology.name + ".json");
    CHECK(t.name == m.topology.name);
    CHECK(t.num_vertices == m.topology.num_vertices);
    CHECK(t.region_names == m.topology.region_names);
    CHECK(t.region_vertices == m.topology.region_vertices);
    REQUIRE(t.keypoints7.size() == 7);
    for (int i = 0; i < 7; ++i)
      CHECK(t.keypoints7[i].vertices == m.topology.keypoints7[i].vertices);
    CHECK(t.triangles.has_value() == m.topology.triangles.has_value());
    if (t.triangles) CHECK(*t.triangles == *m.topology.triangles);
  }
}

TEST_CASE("ear flaps are smooth, non-degenerate surfaces", "[synthetic]") {
  for (int side : {-1, 1}) {
    const Eigen::Vector3d bottom = EarPoint(side, 0, 0), top = EarPoint(side, 1, 0);
    CHECK(top.y() - bottom.y() == Approx(60));
    // Rim at mid height: about 30 mm from the root, outwards.
    const Eigen::Vector3d root = EarPoint(side, 0.5, 0), rim = EarPoint(side, 0.5, 1);
    CHECK((rim - root).norm() == Approx(30).margin(3));
    CHECK(side * (rim.x() - root.x()) > 10);
    // Even at the ends the flap has width (no zero-area triangles).
    CHECK((EarPoint(side, 0, 1) - EarPoint(side, 0, 0)).norm() > 2);
  }
}

}  // namespace
}  // namespace ssme::synthetic

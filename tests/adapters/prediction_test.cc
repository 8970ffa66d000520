#include "adapters/prediction.h"

#include <catch2/catch.hpp>
#include <fstream>
#include <iterator>

#include "adapters/adapter_common.h"
#include "adapters/camera_conventions.h"
#include "adapters/prediction_fixture.h"
#include "core/error.h"

namespace ssme {
namespace {

using test::Fixture;
using test::kFrames;

PredictionSequence Open(const Fixture& fx, const std::string& dir, size_t entry = 0) {
  const std::vector<MethodEntry> entries = LoadMethod(dir);
  REQUIRE(entries.size() > entry);
  return OpenPrediction(entries[entry], fx.gt, 0);
}

Eigen::Vector2d Pixel(const MeshFrame& frame, size_t i) {
  Eigen::Vector2d p;
  REQUIRE(ProjectView(frame.camera, ToView(frame.camera, frame.vertices[i].cast<double>()), &p));
  return p;
}

// Max over frames and vertices of |adapter pixel - truth pixel|.
template <typename Truth>
double MaxPixelError(const PredictionSequence& seq, Truth truth) {
  double worst = 0;
  REQUIRE(seq.source->NumFrames() == kFrames);
  for (int t = 0; t < kFrames; ++t) {
    const MeshFrame frame = seq.source->LoadFrame(t);
    for (size_t i = 0; i < frame.vertices.size(); ++i) {
      worst = std::max(worst, (Pixel(frame, i) - truth(t, i)).norm());
    }
  }
  return worst;
}

TEST_CASE("Pinhole adapters (perspective, half-res perspective, mpt, hrn) project alike") {
  const Fixture fx("pinhole");
  const auto truth = [&](int t, size_t i) { return fx.PinholePixel(t, i); };
  const std::vector<std::pair<std::string, std::string>> methods = {
      {"perspective", fx.WritePerspective("persp")},
      {"perspective half-res ply", fx.WritePerspectiveHalf("half")},
      {"mpt", fx.WriteMpt("mpt")},
      {"hrn", fx.WriteHrn("hrn")}};
  for (const auto& [label, dir] : methods) {
    INFO(label);
    const PredictionSequence seq = Open(fx, dir);
    CHECK(seq.missing_frames.empty());
    CHECK(seq.unmatched_files.empty());
    const double error = MaxPixelError(seq, truth);
    CHECK(error < 1e-3);
    // The 3D vertex set is the world geometry up to a proper similarity (same CD after NoW
    // alignment).
    for (int t : {0, kFrames - 1}) {
      bool reflected = true;
      const double residual =
          test::SimilarityResidual(seq.source->LoadFrame(t).vertices, fx.world[t], &reflected);
      CHECK(residual < 1e-3);  // mm
      CHECK_FALSE(reflected);
    }
    CHECK(std::holds_alternative<PinholeCamera>(seq.source->LoadFrame(0).camera));
  }
  // mpt with units_to_mm gives millimetres (rigid CD needs them).
  const MeshFrame mpt = Open(fx, methods[2].second).source->LoadFrame(1);
  CHECK((mpt.vertices[5] - fx.world[1][5]).norm() < 1e-3f);
}

TEST_CASE("Orthographic adapters (screen with each flip, ortho_crop with and without prescale)") {
  const Fixture fx("ortho");
  const auto truth = [&](int t, size_t i) { return Eigen::Vector2d(fx.screen[t][i].head<2>()); };
  const std::vector<std::pair<std::string, std::string>> methods = {
      {"screen none", fx.WriteScreen("s_none", "none")},
      {"screen H", fx.WriteScreen("s_h", "H")},
      {"screen H-1", fx.WriteScreen("s_h1", "H-1")},
      {"ortho_crop", fx.WriteOrthoCrop("oc1", 1)},
      {"ortho_crop prescale 0.25", fx.WriteOrthoCrop("oc4", 0.25)}};
  for (const auto& [label, dir] : methods) {
    INFO(label);
    const PredictionSequence seq = Open(fx, dir);
    CHECK(MaxPixelError(seq, truth) < 1e-3);
    for (int t : {0, kFrames - 1}) {
      const MeshFrame frame = seq.source->LoadFrame(t);
      REQUIRE(IsOrthographic(frame.camera));
      bool reflected = true;
      // Right-handed and similar to V (screen: (u, v, d) = A V + b with A a scaled rotation).
      const double residual =
          test::SimilarityResidual(frame.vertices, fx.ortho_vertices[t], &reflected);
      CHECK(residual < 1e-3);
      CHECK_FALSE(reflected);
      // Depth: a positive multiple of the truth's d (smaller is closer), up to an offset.
      const auto depth = [&](size_t i) {
        return ToView(frame.camera, frame.vertices[i].cast<double>()).z();
      };
      const double kappa = (depth(200) - depth(0)) / (fx.screen[t][200].z() - fx.screen[t][0].z());
      CHECK(kappa > 0);
      for (size_t i : {17u, 111u, 333u}) {
        CHECK(depth(i) - depth(0) ==
              Approx(kappa * (fx.screen[t][i].z() - fx.screen[t][0].z())).margin(1e-4));
      }
    }
  }
}

TEST_CASE("Temporal smoothing: a second entry, equal across equivalent adapters") {
  const Fixture fx("smooth");
  const std::string a = fx.WritePerspective("persp_s", "\"temporal_sigma\": 1");
  const std::string b = fx.WriteMpt("mpt_s", "\"units_to_mm\": 1000, \"temporal_sigma\": 1");
  const std::vector<MethodEntry> entries = LoadMethod(a);
  REQUIRE(entries.size() == 2);
  CHECK(entries[0].method.id == "persp_s");
  CHECK(entries[0].method.category == "single-image");
  CHECK(entries[0].method.temporal_sigma == 0);
  CHECK(entries[1].method.id == "persp_s_smoothed");
  CHECK(entries[1].method.folder == "persp_s");
  CHECK(entries[1].method.category == "sequence");
  CHECK(entries[1].definition.category == "single-image");
  CHECK(entries[1].method.temporal_sigma == 1);
  const PredictionSequence sa = Open(fx, a, 1), sb = Open(fx, b, 1);
  double worst = 0, moved = 0;
  for (int t = 0; t < kFrames; ++t) {
    const MeshFrame fa = sa.source->LoadFrame(t), fb = sb.source->LoadFrame(t);
    for (size_t i = 0; i < fa.vertices.size(); i += 7) {
      worst = std::max(worst, (Pixel(fa, i) - Pixel(fb, i)).norm());
      moved = std::max(moved, (Pixel(fa, i) - fx.PinholePixel(t, i)).norm());
    }
  }
  CHECK(worst < 1e-3);
  CHECK(moved > 0.1);  // the filter did something (the motion is not linear in (u, v, d))
}

TEST_CASE("Frame matching: missing frames, unmatched files, duplicate meshes") {
  const Fixture fx("matching");
  const std::string dir = fx.WritePerspective("match");
  std::filesystem::remove(dir + "/seq/meshes/000003.obj");
  test::WriteObjText(dir + "/seq/meshes/000099.obj", fx.world[0], fx.face.triangles);
  test::WriteText(dir + "/seq/meshes/notes.txt", "ignored");
  PredictionSequence seq = Open(fx, dir);
  CHECK(seq.missing_frames == std::vector<size_t>{3});
  REQUIRE(seq.unmatched_files.size() == 1);
  CHECK_THAT(seq.unmatched_files[0], Catch::EndsWith("000099.obj"));
  CHECK_THAT(seq.unmatched_files[0], !Catch::StartsWith("/"));
  CHECK_FALSE(seq.source->HasFrame(3));
  CHECK(seq.source->HasFrame(4));
  CHECK(seq.source->NumFrames() == kFrames);
  test::WriteObjText(dir + "/seq/meshes/000004.OBJ", fx.world[0], fx.face.triangles);
  test::WriteText(dir + "/seq/meshes/000004.ply", "ply\n");
  REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("frame 000004 has two meshes"));
  // No sequence folder: every frame missing, no side files needed.
  std::filesystem::remove_all(dir + "/seq");
  seq = Open(fx, dir);
  CHECK(seq.missing_frames.size() == kFrames);
}

TEST_CASE("Convention mistakes are caught with a message naming file, frame and hint") {
  const Fixture fx("mistakes");
  // Wrong y flip: the face is upside down relative to the GT.
  REQUIRE_THROWS_WITH(
      Open(fx, fx.WriteScreen("flip_none", "none", "H")),
      Catch::Contains("upside down") && Catch::Contains("y_flip") && Catch::Contains("000000.obj"));
  REQUIRE_THROWS_WITH(Open(fx, fx.WriteScreen("flip_h", "H", "none")),
                      Catch::Contains("upside down"));
  // "H" vs "H-1" is a one-pixel shift: not detectable (documented); it shows as a 1 px offset.
  {
    const PredictionSequence seq = Open(fx, fx.WriteScreen("flip_h_vs_h1", "H", "H-1"));
    const MeshFrame frame = seq.source->LoadFrame(2);
    CHECK(Pixel(frame, 10).y() - fx.screen[2][10].y() == Approx(1).margin(1e-3));
  }
  // Wrong units: vertices in metres with t in millimetres collapse onto the principal point.
  {
    const std::string dir = fx.WritePerspective("units");
    std::vector<std::vector<Eigen::Vector3f>> metres = fx.world;
    for (auto& f : metres) {
      for (auto& v : f) v /= 1000;
    }
    fx.WriteMeshes(dir, metres);
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("wrong units") &&
                                           Catch::Contains("000000.obj") &&
                                           Catch::Contains("frame 000000"));
  }
  // mpt without units_to_mm: projections are scale invariant, so SSME is unaffected; only the
  // CD vertex set is in metres (matters for rigid CD only). Not detectable from the images.
  {
    const PredictionSequence seq = Open(fx, fx.WriteMpt("mpt_metres", ""));
    const MeshFrame frame = seq.source->LoadFrame(0);
    CHECK((Pixel(frame, 9) - fx.PinholePixel(0, 9)).norm() < 1e-3);
    CHECK(frame.vertices[9].z() == Approx(fx.world[0][9].z() / 1000));
  }
  // EMOCA's prescale forgotten: the face comes out 4x too large.
  REQUIRE_THROWS_WITH(Open(fx, fx.WriteOrthoCrop("no_prescale", 0.25, false)),
                      Catch::Contains("ratio") && Catch::Contains("prescale"));
  // tform passed inverted (crop -> original).
  REQUIRE_THROWS_WITH(Open(fx, fx.WriteOrthoCrop("inv_tform", 1, true, -1, true)),
                      Catch::Contains("tform"));
  // Non-affine tform.
  REQUIRE_THROWS_WITH(
      Open(fx, fx.WriteOrthoCrop("proj_tform", 1, true, -1, false, "[0.001, 0, 1]")),
      Catch::Contains("not [0, 0, 1]") && Catch::Contains("frames.000000.tform"));
  // Camera off the face: most vertices outside the image.
  {
    const std::string dir = fx.WritePerspective("offimage");
    PinholeCamera c = test::PredCamera();
    c.cx += 2000;
    test::WriteText(dir + "/seq/cameras.json",
                    fmt::format("{{\"image_size\": [640, 480], \"camera\": {}}}",
                                Fixture::CameraJson(c.K(), c.cam_from_world)));
    REQUIRE_THROWS_WITH(Open(fx, dir),
                        Catch::Contains("project inside") && Catch::Contains("frame 000000"));
    // ... unless the sanity checks are switched off.
    const std::string off = fx.MethodDir("offimage", "perspective", "\"sanity_check\": false");
    CHECK_NOTHROW(Open(fx, off));
    // The default "warn" mode reports the problem and still evaluates; strict makes it an error.
    const std::string warn = fx.MethodDir("offimage", "perspective", "\"sanity_check\": \"warn\"");
    const PredictionSequence warned = Open(fx, warn);
    REQUIRE(warned.warnings.size() == 1);
    CHECK_THAT(warned.warnings[0], Catch::Contains("project inside"));
    // The warning names the mesh relative to the prediction root, however the root was typed.
    CHECK_THAT(warned.warnings[0], Catch::StartsWith("offimage/seq/meshes/000000."));
    const std::string dotted = fx.root + "/pred/./../pred/offimage";
    MethodEntry dotted_entry = LoadMethod(warn).front();
    dotted_entry.dir = dotted;
    CHECK(OpenPrediction(dotted_entry, fx.gt, 0, false).warnings == warned.warnings);
    CHECK_NOTHROW(warned.source->LoadFrame(1));
    CHECK_THROWS_WITH(OpenPrediction(LoadMethod(warn).front(), fx.gt, 0, /*strict_sanity=*/true),
                      Catch::Contains("project inside"));
  }
}

TEST_CASE("Missing camera / cams / tracker / hrn entries name the mesh file and the frame") {
  const Fixture fx("missing_cam");
  const std::vector<std::string> dirs = {fx.WritePerspectiveHalf("p", 2),
                                         fx.WriteMpt("m", "\"units_to_mm\": 1000", 2),
                                         fx.WriteHrn("h", 2), fx.WriteOrthoCrop("o", 1, true, 2)};
  for (const std::string& dir : dirs) {
    INFO(dir);
    REQUIRE_THROWS_WITH(Open(fx, dir),
                        Catch::Contains("000002.") && Catch::Contains("frame 000002"));
  }
  std::filesystem::remove(fx.root + "/pred/o/seq/cams.json");
  REQUIRE_THROWS_WITH(Open(fx, dirs[3]),
                      Catch::Contains("cams.json") && Catch::Contains("does not exist"));
}

// Replaces the first number after `key` in a side file (a JSON number or the first of an array).
void ReplaceFirstNumber(const std::string& path, const std::string& key, const std::string& value) {
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = text.find(key);
  REQUIRE(at != std::string::npos);
  const size_t begin = text.find_first_of("-0123456789", at + key.size());
  const size_t end = text.find_first_of(",]}", begin);
  text.replace(begin, end - begin, value);
  std::ofstream(path) << text;
}

TEST_CASE("Cameras the adapters compose from finite numbers must stay in range (protocol 1.6)") {
  const Fixture fx("camera_range");
  // An HRN focal length and a DECA scale large enough that every flow would overflow.
  const std::string hrn = fx.WriteHrn("h");
  ReplaceFirstNumber(fx.root + "/pred/h/seq/hrn_cams.json", "\"focal\"", "1e300");
  REQUIRE_THROWS_WITH(Open(fx, hrn).source->LoadFrame(0),
                      Catch::Contains("hrn_cams.json: frames.000000.tform: the crop camera") &&
                          Catch::Contains("out of range: fx = 1e+300 is outside (0, 10000000] px"));
  const std::string deca = fx.WriteOrthoCrop("o", 1);
  ReplaceFirstNumber(fx.root + "/pred/o/seq/cams.json", "\"cam\"", "1e300");
  REQUIRE_THROWS_WITH(Open(fx, deca).source->LoadFrame(0),
                      Catch::Contains("cams.json: frame 000000: the camera made from its entry "
                                      "is out of range: A has a value of magnitude"));
  // A temporal_sigma whose 2 sigma^2 underflows.
  REQUIRE_THROWS_WITH(LoadMethod(fx.MethodDir("ts", "perspective", "\"temporal_sigma\": 1e-300")),
                      Catch::Contains("options.temporal_sigma = 1e-300 is outside [0.01, 10000]"));
}

TEST_CASE("Vertex counts, triangles and options are checked") {
  const Fixture fx("checks");
  // Topology with another vertex count.
  {
    const std::string dir = fx.WritePerspective("count");
    fx.MethodDir("count", "perspective", "", 5023);
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("000000.obj") &&
                                           Catch::Contains("441 vertices") &&
                                           Catch::Contains("5023"));
  }
  // Frame 4 with other triangles.
  {
    const std::string dir = fx.WritePerspective("tris");
    std::vector<Triangle> other = fx.face.triangles;
    std::swap(other[0], other[1]);
    test::WriteObjText(dir + "/seq/meshes/000004.obj", fx.world[4], other);
    const PredictionSequence seq = Open(fx, dir);
    CHECK_NOTHROW(seq.source->LoadFrame(3));
    REQUIRE_THROWS_WITH(seq.source->LoadFrame(4), Catch::Contains("frame 000004") &&
                                                      Catch::Contains("triangles differ") &&
                                                      Catch::Contains("frame 000000"));
  }
  // Options.
  REQUIRE_THROWS_WITH(
      LoadMethod(fx.MethodDir("opt", "perspective", "\"y_flip\": \"H\"")),
      Catch::Contains("options.y_flip") &&
          Catch::Contains("valid: temporal_sigma, sanity_check, min_inside_fraction"));
  REQUIRE_THROWS_WITH(LoadMethod(fx.MethodDir("opt", "screen", "\"depth\": \"larger-is-closer\"")),
                      Catch::Contains("needs options.y_flip") && Catch::Contains("H-1"));
  REQUIRE_THROWS_WITH(LoadMethod(fx.MethodDir(
                          "opt", "screen", "\"y_flip\": \"h\", \"depth\": \"larger-is-closer\"")),
                      Catch::Contains("options.y_flip is \"h\""));
  REQUIRE_THROWS_WITH(LoadMethod(fx.MethodDir("opt", "ortho_crop", "\"prescale\": -1")),
                      Catch::Contains("options.prescale must be a positive number"));
  REQUIRE_THROWS_WITH(LoadMethod(fx.MethodDir("opt", "perspective", "\"temporal_sigma\": 0")),
                      Catch::Contains("temporal_sigma"));
  REQUIRE_THROWS_WITH(
      LoadMethod(fx.MethodDir("opt", "deca", "")),
      Catch::Contains("adapter \"deca\" is unknown") && Catch::Contains("ortho_crop"));
  CHECK(AdapterOptionNames("mpt") == std::vector<std::string>{"units_to_mm", "temporal_sigma",
                                                              "sanity_check",
                                                              "min_inside_fraction"});
}

TEST_CASE("hrn and ortho_crop camera folding against direct formulas") {
  // HRN with a rotating crop tform: pixel = inv(tform) [u_c, v_c, 1], u_c = f x / (d - z) + c,
  // v_c = (crop - 1) - (f y / (d - z) + c).
  Eigen::Matrix3d tform = Eigen::Matrix3d::Identity();
  tform.topLeftCorner<2, 2>() = 0.37 * Eigen::Rotation2Dd(-0.4).toRotationMatrix();
  tform(0, 2) = -50;
  tform(1, 2) = 20;
  const PinholeCamera c = adapter_internal::HrnCamera(1015, 112, 10, 224, tform, "test");
  CHECK(c.cam_from_world.rotation.determinant() == Approx(1));
  for (const Eigen::Vector3d& y :
       {Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(-0.7, 0.9, -0.4)}) {
    const double zc = 10 - y.z();
    const Eigen::Vector3d crop(1015 * y.x() / zc + 112, 223 - (1015 * y.y() / zc + 112), 1);
    const Eigen::Vector3d expected = tform.inverse() * crop;
    Eigen::Vector2d got;
    REQUIRE(c.Project(y, &got));
    CHECK((got - expected.head<2>()).norm() < 1e-9);
  }
  // A shearing tform cannot be a pinhole camera.
  tform(0, 1) += 0.1;
  REQUIRE_THROWS_WITH(adapter_internal::HrnCamera(1015, 112, 10, 224, tform, "where"),
                      Catch::Contains("where") && Catch::Contains("shears"));
  // ortho_crop: protocol 5.10 forward formula, u = (p' + 0.5) / prescale - 0.5.
  Eigen::Matrix3d t2 = Eigen::Matrix3d::Identity();
  t2.topLeftCorner<2, 2>() << 0.2, 0.05, -0.05, 0.2;
  t2(0, 2) = -30;
  t2(1, 2) = -12;
  const OrthographicCamera o = OrthoCropCamera(7.5, 0.02, -0.01, t2, 224, 0.25);
  const Eigen::Vector3d x(0.05, -0.03, 0.02);
  const Eigen::Vector3d crop((7.5 * (x.x() + 0.02) + 1) * 112, (-7.5 * (x.y() - 0.01) + 1) * 112,
                             1);
  const Eigen::Vector3d prescaled = t2.inverse() * crop;
  const Eigen::Vector2d pixel = (prescaled.head<2>().array() + 0.5) / 0.25 - 0.5;
  const Eigen::Vector3d view = o.ToView(x);
  CHECK((view.head<2>() - pixel).norm() < 1e-9);
  CHECK(view.z() == Approx(-7.5 * x.z()));
}

}  // namespace
}  // namespace ssme

// Convention mistakes per adapter that prediction_test.cc does not cover: each one is
// an InputError naming the file and the frame, either from the side-file checks or from the
// sanity checks (method.json "sanity_check": "error", as the fixture writes it). The mistakes
// that cannot be detected are measured through the metrics in equivalence_test.cc.

#include <catch2/catch.hpp>
#include <fstream>
#include <regex>

#include "adapters/adapter_common.h"
#include "adapters/camera_conventions.h"
#include "adapters/prediction.h"
#include "adapters/prediction_fixture.h"
#include "core/error.h"

namespace ssme {
namespace {

using test::Fixture;
using test::FrameName;
using test::kFrames;

PredictionSequence Open(const Fixture& fx, const std::string& dir) {
  return OpenPrediction(LoadMethod(dir).front(), fx.gt, 0);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Replaces the first match of `pattern` in the file by `replacement` (REQUIREs a match).
void Edit(const std::string& path, const std::string& pattern, const std::string& replacement) {
  const std::string text = ReadText(path);
  const std::regex re(pattern);
  REQUIRE(std::regex_search(text, re));
  test::WriteText(
      path, std::regex_replace(text, re, replacement, std::regex_constants::format_first_only));
}

TEST_CASE("Wrong vertex count is refused by every adapter, naming file and frame") {
  const Fixture fx("conv_count");
  const std::vector<std::pair<std::string, std::string>> methods = {
      {"screen", fx.WriteScreen("screen", "H")},
      {"ortho_crop", fx.WriteOrthoCrop("ortho_crop", 1)},
      {"mpt", fx.WriteMpt("mpt")},
      {"hrn", fx.WriteHrn("hrn")}};
  for (const auto& [adapter, dir] : methods) {
    INFO(adapter);
    // FLAME's 5023 vertices declared, the fixture's 441 written (e.g. an export without the neck).
    const std::string options = adapter == "screen"
                                    ? "\"y_flip\": \"H\", \"depth\": \"larger-is-closer\""
                                : adapter == "mpt" ? "\"units_to_mm\": 1000"
                                                   : "";
    fx.MethodDir(adapter, adapter, options, 5023);
    REQUIRE_THROWS_WITH(Open(fx, dir),
                        Catch::Contains("000000.obj") && Catch::Contains("frame 000000") &&
                            Catch::Contains("441 vertices") && Catch::Contains("5023"));
  }
}

TEST_CASE("A missing side file names itself and the mesh that needs it") {
  const Fixture fx("conv_side");
  const std::vector<std::pair<std::string, std::string>> files = {
      {fx.WritePerspective("p"), "cameras.json"},
      {fx.WriteMpt("m"), "tracker.json"},
      {fx.WriteHrn("h"), "hrn_cams.json"}};
  for (const auto& [dir, file] : files) {
    INFO(file);
    std::filesystem::remove(dir + "/seq/" + file);
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains(file) && Catch::Contains("does not exist") &&
                                           Catch::Contains("000000.") &&
                                           Catch::Contains("frame 000000"));
  }
}

TEST_CASE("ortho_crop (DECA / EMOCA) mistakes") {
  const Fixture fx("conv_ortho");
  // An entry without its cam (only the tform dumped).
  {
    const std::string dir = fx.WriteOrthoCrop("no_cam", 1);
    Edit(dir + "/seq/cams.json", R"("000003": \{"cam": \[[-0-9., ]*\], )", R"("000003": {)");
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("cams.json") &&
                                           Catch::Contains("frames.000003") &&
                                           Catch::Contains("missing \"cam\""));
  }
  // No crop_size anywhere.
  {
    const std::string dir = fx.WriteOrthoCrop("no_crop_size", 1);
    test::WriteText(dir + "/seq/cams.json",
                    std::regex_replace(ReadText(dir + "/seq/cams.json"),
                                       std::regex(R"(, "crop_size": 224)"), ""));
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("frames.000000") &&
                                           Catch::Contains("crop_size") && Catch::Contains("224"));
  }
  // DECA's decode uses inv(tform).T (row vectors); dumping that one breaks the last row.
  {
    const Eigen::Matrix3d tform = Fixture::CropTform(1);
    const std::string dir = fx.WriteOrthoCrop("row_vector_tform", 1);
    Edit(dir + "/seq/cams.json", R"("tform": \[\[[^"]*?\]\])",
         "\"tform\": " + test::MatrixJson(tform.inverse().transpose()));
    REQUIRE_THROWS_WITH(Open(fx, dir),
                        Catch::Contains("frames.000000.tform") && Catch::Contains("not [0, 0, 1]"));
  }
  // Crop pixels taken for image pixels (tform = identity: the crop was never undone).
  {
    const std::string dir = fx.WriteOrthoCrop("identity_tform", 1);
    test::WriteText(dir + "/seq/cams.json",
                    std::regex_replace(
                        ReadText(dir + "/seq/cams.json"), std::regex(R"("tform": \[\[[^"]*?\]\])"),
                        "\"tform\": " + test::MatrixJson(Eigen::Matrix3d::Identity())));
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("000000.obj") &&
                                           Catch::Contains("frame 000000") &&
                                           Catch::Contains("tform"));
  }
  // A non-positive scale s (e.g. cam stored as [tx, ty, s]).
  {
    const std::string dir = fx.WriteOrthoCrop("cam_order", 1);
    Edit(dir + "/seq/cams.json", R"("cam": \[8, 0.01, -0.02\])", R"("cam": [0.01, -0.02, 8])");
    CHECK_NOTHROW(LoadMethod(dir));
    // s = 0.01 is positive: the face shrinks to a few pixels, which the sanity check sees.
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("frame 000000") &&
                                           (Catch::Contains("ratio") || Catch::Contains("inside")));
    Edit(dir + "/seq/cams.json", R"("cam": \[0.01, -0.02, 8\])", R"("cam": [-0.02, 0.01, 8])");
    REQUIRE_THROWS_WITH(
        Open(fx, dir), Catch::Contains("frames.000000.cam") && Catch::Contains("must be positive"));
  }
}

TEST_CASE("hrn mistakes") {
  const Fixture fx("conv_hrn");
  // trans_params [w0, h0, s, tx, ty] dumped instead of the tform the recipe computes from them.
  {
    const std::string dir = fx.WriteHrn("trans_params");
    Edit(dir + "/seq/hrn_cams.json", R"("000000": \{"tform": \[\[[^"]*?\]\]\})",
         R"("000000": {"tform": [640, 480, 0.45, 320, 240]})");
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("hrn_cams.json") &&
                                           Catch::Contains("frames.000000.tform") &&
                                           Catch::Contains("expected 9 numbers, found 5"));
  }
  // tform inverted (crop -> original) for every frame.
  {
    const std::string dir = fx.WriteHrn("inverted");
    std::string text = ReadText(dir + "/seq/hrn_cams.json");
    const std::regex re(R"("tform": \[\[[^"]*?\]\])");
    std::smatch m;
    REQUIRE(std::regex_search(text, m, re));
    // Recover the written tform from the fixture's formula and write its inverse everywhere.
    const PinholeCamera c = test::PredCamera();
    Eigen::Matrix3d k_crop;
    k_crop << 1015, 0, 112, 0, 1015, 111, 0, 0, 1;
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d tform = k_crop * rz.transpose() * c.K().inverse();
    REQUIRE(m.str() == "\"tform\": " + test::MatrixJson(tform));
    test::WriteText(
        dir + "/seq/hrn_cams.json",
        std::regex_replace(text, re, "\"tform\": " + test::MatrixJson(tform.inverse())));
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("000000.obj") &&
                                           Catch::Contains("frame 000000") &&
                                           Catch::Contains("hrn_cams.json tform"));
  }
  // The mesh saved after HRN's camera transform (z_c = 10 - z already applied): the face is
  // mirrored in depth and sits behind the camera once more, so it leaves the image.
  {
    const std::string dir = fx.WriteHrn("after_to_camera");
    std::vector<std::vector<Eigen::Vector3f>> moved(kFrames);
    const PinholeCamera c = test::PredCamera();
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (int t = 0; t < kFrames; ++t) {
      for (const auto& v : fx.world[t]) {
        const Eigen::Vector3d y =
            Eigen::Vector3d(1, -1, -1).asDiagonal() *
            (10.0 / 610 * rz.transpose() * (c.cam_from_world * v.cast<double>()) -
             Eigen::Vector3d(0, 0, 10));
        moved[t].push_back(Eigen::Vector3d(y.x(), y.y(), 10 - y.z()).cast<float>());
      }
    }
    fx.WriteMeshes(dir, moved);
    REQUIRE_THROWS_WITH(Open(fx, dir),
                        Catch::Contains("000000.obj") && Catch::Contains("frame 000000"));
  }
}

TEST_CASE("mpt mistakes") {
  const Fixture fx("conv_mpt");
  // The crop box not undone (K of the 512 image used as if it were the original image's). With a
  // Multiface-like box (1300 px including 300 / 400 px of padding, downsampled to 512) the face
  // shrinks to 0.39 of its size: caught by the keypoint spread check. With a box close to 512 px
  // (the fixture's 400 px one, 1.28x) the mistake only shifts and scales the face a little: not
  // detectable, documented in docs/adapters.md, and shown here.
  {
    const std::string dir = fx.WriteMpt("no_crop");
    const PinholeCamera c = test::PredCamera();
    const double x0 = -300, y0 = -400, size = 1300;
    const Eigen::Matrix3d k = test::MptProcessedK(c.fx, c.fy, c.cx, c.cy, x0, y0, size);
    std::string frames;
    for (int t = 0; t < kFrames; ++t) {
      frames +=
          fmt::format("{}\"{}\": {{\"K\": {}, \"R\": {}, \"t\": {}}}", t ? ", " : "", FrameName(t),
                      test::MatrixJson(k), test::MatrixJson(c.cam_from_world.rotation),
                      test::VectorJson(c.cam_from_world.translation / 1000));
    }
    const auto write = [&](double cx0, double cy0, double csize) {
      test::WriteText(dir + "/seq/tracker.json",
                      fmt::format("{{\"image_size\": [512, 512], \"crop\": {{\"x0\": {}, "
                                  "\"y0\": {}, \"size\": {}}}, \"frames\": {{{}}}}}",
                                  cx0, cy0, csize, frames));
    };
    write(x0, y0, size);
    const PredictionSequence right = Open(fx, dir);
    Eigen::Vector2d p;
    const MeshFrame frame = right.source->LoadFrame(0);
    REQUIRE(ProjectView(frame.camera, ToView(frame.camera, frame.vertices[7].cast<double>()), &p));
    CHECK((p - fx.PinholePixel(0, 7)).norm() < 1e-3);
    write(0, 0, 512);
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("000000.obj") &&
                                           Catch::Contains("frame 000000") &&
                                           Catch::Contains("tracker.json crop"));
    const std::string near = fx.WriteMpt("no_crop_near");
    Edit(near + "/seq/tracker.json", R"("crop": \{[^}]*\})",
         R"("crop": {"x0": 0, "y0": 0, "size": 512})");
    const MeshFrame shifted = Open(fx, near).source->LoadFrame(0);
    REQUIRE(ProjectView(shifted.camera, ToView(shifted.camera, shifted.vertices[7].cast<double>()),
                        &p));
    CHECK((p - fx.PinholePixel(0, 7)).norm() > 20);  // wrong by tens of pixels, yet accepted
  }
  // image_size of the original image (Multiface's 2048 x 1334) instead of the tracker's 512 x 512:
  // the face shrinks by 512 / 2048. (For an original close to 512 px the error is as small as the
  // ratio and goes unnoticed, like the crop above.)
  {
    const std::string dir = fx.WriteMpt("original_size");
    Edit(dir + "/seq/tracker.json", R"("image_size": \[512, 512\])",
         R"("image_size": [2048, 1334])");
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("frame 000000") &&
                                           Catch::Contains("ratio") &&
                                           Catch::Contains("image_size"));
  }
  // No crop entry at all.
  {
    const std::string dir = fx.WriteMpt("crop_missing");
    Edit(dir + "/seq/tracker.json", R"("crop": \{[^}]*\}, )", "");
    REQUIRE_THROWS_WITH(Open(fx, dir),
                        Catch::Contains("tracker.json") && Catch::Contains("missing \"crop\""));
  }
  // The checkpoint's unknown keys (e.g. a whole 'opencv' dict with extra entries) are refused.
  {
    const std::string dir = fx.WriteMpt("extra_key");
    Edit(dir + "/seq/tracker.json", R"("000002": \{)", R"("000002": {"dist": [0, 0, 0, 0, 0], )");
    REQUIRE_THROWS_WITH(
        Open(fx, dir), Catch::Contains("frames.000002") && Catch::Contains("unknown key \"dist\""));
  }
}

TEST_CASE("perspective and screen mistakes") {
  const Fixture fx("conv_persp");
  // cameras.json without image_size.
  {
    const std::string dir = fx.WritePerspective("no_size");
    Edit(dir + "/seq/cameras.json", R"("image_size": \[640, 480\], )", "");
    REQUIRE_THROWS_WITH(Open(fx, dir),
                        Catch::Contains("cameras.json") && Catch::Contains("image_size"));
  }
  // K of a half-resolution image declared as full resolution: the face is half its size.
  {
    const std::string dir = fx.WritePerspectiveHalf("half_as_full");
    Edit(dir + "/seq/cameras.json", R"("image_size": \[320, 240\])", R"("image_size": [640, 480])");
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("frame 000000") &&
                                           Catch::Contains("ratio") &&
                                           Catch::Contains("image_size"));
  }
  // A screen dump left in crop pixels (SADRNet's 256 position map without the inverse crop
  // transform): scaled and shifted, so the keypoint check fails.
  {
    const std::string dir = fx.WriteScreen("crop_pixels", "none");
    std::vector<std::vector<Eigen::Vector3f>> crop(kFrames);
    for (int t = 0; t < kFrames; ++t) {
      for (const Eigen::Vector3d& s : fx.screen[t]) {
        crop[t].emplace_back(0.4 * (s.x() - 200), 0.4 * (s.y() - 120), 0.4 * s.z());
      }
    }
    fx.WriteMeshes(dir, crop);
    REQUIRE_THROWS_WITH(Open(fx, dir), Catch::Contains("000000.obj") &&
                                           Catch::Contains("frame 000000") &&
                                           Catch::Contains("original-image pixels"));
  }
}

TEST_CASE("EMOCA's scaling_factor: options.prescale is the pixel-centre resize of skimage/OpenCV") {
  // EMOCA's TestData rescales the image by scaling_factor f (0.25 in its demo) with skimage, whose
  // resize (like cv::resize) samples pre-scaled pixel p' at original (p' + 0.5) / f - 0.5, i.e. it
  // maps original pixel p to p' = (p + 0.5) f - 0.5. protocol 5.10's prescale undoes exactly that,
  // so prescale f with the dataset's tform equals prescale 1 with tform composed with the resize
  // (docs/adapters.md's EMOCA recipe); the former divide-by-f rule was 0.5 / f - 0.5 = 1.5 px off.
  const double f = 0.25;
  const Eigen::Matrix3d tform = Fixture::CropTform(f);
  Eigen::Matrix3d resize = Eigen::Matrix3d::Identity();  // original p -> pre-scaled p'
  resize(0, 0) = resize(1, 1) = f;
  resize(0, 2) = resize(1, 2) = 0.5 * f - 0.5;
  const OrthographicCamera definition = OrthoCropCamera(8, 0.01, -0.02, tform, 224, f);
  const OrthographicCamera exact = OrthoCropCamera(8, 0.01, -0.02, tform * resize, 224, 1);
  CHECK((definition.A - exact.A).norm() < 1e-9 * exact.A.norm());
  for (const Eigen::Vector3d& x :
       {Eigen::Vector3d(0.03, -0.05, 0.01), Eigen::Vector3d(-0.08, 0.06, -0.02)}) {
    const Eigen::Vector3d a = definition.ToView(x), b = exact.ToView(x);
    CHECK(a.x() == Approx(b.x()).margin(1e-9));
    CHECK(a.y() == Approx(b.y()).margin(1e-9));
    CHECK(a.z() == Approx(b.z()).margin(1e-12));
    // The rule written out: crop pixel c -> pre-scaled p' = inv(tform) c -> original pixel
    // (p' + 0.5) / f - 0.5, where the resize samples p'.
    const Eigen::Vector3d c((8 * (x.x() + 0.01) + 1) * 112, (-8 * (x.y() - 0.02) + 1) * 112, 1);
    const Eigen::Vector3d p = tform.inverse() * c;
    CHECK(a.x() == Approx((p.x() + 0.5) / f - 0.5).margin(1e-9));
    CHECK(a.y() == Approx((p.y() + 0.5) / f - 0.5).margin(1e-9));
    CHECK(std::abs(a.x() - p.x() / f) == Approx(0.5 / f - 0.5).margin(1e-9));
  }
  // With prescale 1 the image pixel is p' itself.
  const OrthographicCamera one = OrthoCropCamera(8, 0.01, -0.02, tform, 224, 1);
  const Eigen::Vector3d c((8 * (0.03 + 0.01) + 1) * 112, (-8 * (-0.05 - 0.02) + 1) * 112, 1);
  CHECK(one.ToView({0.03, -0.05, 0.01}).head<2>().isApprox((tform.inverse() * c).head<2>(), 1e-12));
}

}  // namespace
}  // namespace ssme

// Per-pixel error maps (protocol 2.11): values from a translating plane, files read back.

#include "io/error_export.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video.hpp>

#include "io/png_io.h"
#include "metrics/ssme.h"

namespace ssme {
namespace {

constexpr int kW = 40, kH = 30;

// A plane at depth 16 under f = 128 moving `px` pixels per frame along x; `x_max` clips it.
InMemoryFrameSource Plane(int frames, double px, double x_max) {
  PinholeCamera cam;
  cam.fx = cam.fy = 128;
  cam.cx = 19.5;
  cam.cy = 14.5;
  std::vector<std::optional<MeshFrame>> out(frames);
  for (int t = 0; t < frames; ++t) {
    MeshFrame f;
    f.camera = cam;
    const double dx = t * px / 8;
    f.vertices = {{float(-8 + dx), -8, 16},
                  {float(x_max + dx), -8, 16},
                  {float(-8 + dx), 8, 16},
                  {float(x_max + dx), 8, 16}};
    out[t] = f;
  }
  return InMemoryFrameSource({{0, 1, 3}, {0, 3, 2}}, out);
}

TEST_CASE("error map values and files", "[error_map]") {
  const auto gt = Plane(6, 1.0, 8);
  const auto pred = Plane(6, 1.25, 0);  // right edge on u = cx + 1.25 t
  SsmeInput input;
  input.gt = &gt;
  input.pred = &pred;
  input.width = kW;
  input.height = kH;
  input.gt_vertex_regions = {1, 1, 1, 1};
  input.regions = {{"face", true}};
  SsmeOptions options;
  options.num_windows = 3;
  options.error_map_frames = {1, 4};
  options.flow_h = 2;
  const auto result = ComputeSsme(input, options);
  REQUIRE(result.error_maps.size() == 2);
  const ErrorMap& map = result.error_maps[0];
  CHECK(map.frame == 1);
  CHECK(map.width == kW);
  CHECK(map.height == kH);
  // Frame 1: windows h = 1..3, |f - f'| = 0.25 h: mean 0.5 where covered (the prediction's
  // right edge is at u = 19.5 + 1.25 = 20.75 at t = 1, so columns 0..20 are covered).
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const float v = map.mean_epe[y * kW + x];
      if (x <= 20) {
        CHECK(v == Approx(0.5).margin(1e-5));
        CHECK(map.windows[y * kW + x] == 3);
        CHECK(map.gt_flow[2 * (y * kW + x)] == Approx(2.0).margin(1e-5));
        CHECK(map.pred_flow[2 * (y * kW + x)] == Approx(2.5).margin(1e-5));
        CHECK(map.pred_flow[2 * (y * kW + x) + 1] == Approx(0.0).margin(1e-5));
      } else {
        CHECK(std::isnan(v));
        CHECK(map.windows[y * kW + x] == 0);
      }
    }
  }
  // Frame 4: one window left (h = 1), 0.25 px; flow_h = 2 is beyond the sequence: no flow values.
  const ErrorMap& last = result.error_maps[1];
  CHECK(last.mean_epe[0] == Approx(0.25).margin(1e-5));
  CHECK(std::isnan(last.gt_flow[0]));

  const auto dir = std::filesystem::temp_directory_path() / "ssme_error_map_test";
  std::filesystem::create_directories(dir);
  const std::string prefix = (dir / "frame1").string();
  const ErrorMapFiles files = WriteErrorMap(map, prefix, {1.0, true});
  CHECK(files.vmax == 1.0);
  const cv::Mat tiff = cv::imread(files.tiff, cv::IMREAD_UNCHANGED);
  REQUIRE(tiff.type() == CV_32FC1);
  REQUIRE(tiff.rows == kH);
  CHECK(tiff.at<float>(3, 5) == map.mean_epe[3 * kW + 5]);
  CHECK(std::isnan(tiff.at<float>(3, 30)));
  const cv::Mat png = cv::imread(files.png, cv::IMREAD_COLOR);
  REQUIRE(png.rows == kH);
  // 0.5 of [0, 1] -> level round(127.5) = 128 of the turbo map; NaN -> black.
  cv::Mat level(1, 1, CV_8UC1, cv::Scalar(128)), expected;
  cv::applyColorMap(level, expected, cv::COLORMAP_TURBO);
  CHECK(png.at<cv::Vec3b>(3, 5) == expected.at<cv::Vec3b>(0, 0));
  CHECK(png.at<cv::Vec3b>(3, 30) == cv::Vec3b(0, 0, 0));
  const cv::Mat flo = cv::readOpticalFlow(files.gt_flo);
  REQUIRE(flo.type() == CV_32FC2);
  CHECK(flo.at<cv::Vec2f>(2, 3)[0] == Approx(2.0).margin(1e-5));
  CHECK(flo.at<cv::Vec2f>(2, 30)[0] > 1e9f);  // Middlebury unknown
  std::ifstream in(files.json);
  const auto sidecar = nlohmann::json::parse(in);
  CHECK(sidecar["vmin"] == 0.0);
  CHECK(sidecar["vmax"] == 1.0);
  CHECK(sidecar["colormap"] == "turbo");
  // Automatic range: the largest finite value.
  const ErrorMapFiles autofiles = WriteErrorMap(map, (dir / "auto").string());
  CHECK(autofiles.vmax == Approx(0.5).margin(1e-5));
  CHECK(OwnErrorMapScale(map) == autofiles.vmax);

  // The encoded PNG (what ssme_eval embeds) decodes to the written file's image: W x H, 3
  // channels, the same pixels.
  const std::vector<uint8_t> encoded = EncodeErrorMapPng(map, 1.0);
  const cv::Mat decoded = cv::imdecode(cv::Mat(encoded), cv::IMREAD_UNCHANGED);
  REQUIRE(decoded.type() == CV_8UC3);
  REQUIRE(decoded.cols == kW);
  REQUIRE(decoded.rows == kH);
  CHECK(cv::norm(decoded, png, cv::NORM_INF) == 0);
  const std::vector<uint8_t> bgr = ColorizeErrorMap(map, 1.0);
  REQUIRE(bgr.size() == 3u * kW * kH);
  CHECK(std::equal(bgr.begin(), bgr.end(), decoded.data));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a map without positive values gets the scale [0, 1]", "[error_map]") {
  ErrorMap map;
  map.width = 2;
  map.height = 1;
  map.mean_epe = {std::numeric_limits<float>::quiet_NaN(), 0.0f};
  map.windows = {0, 1};
  CHECK(OwnErrorMapScale(map) == 1.0);
  map.mean_epe[1] = 0.125f;
  CHECK(OwnErrorMapScale(map) == 0.125);
}

TEST_CASE("the GT render encodes as grey levels, white where there is no GT", "[figures]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<uint8_t> png = EncodeShadingPng({0.2f, 1.0f, nan, 0.5f, 1.5f, -1.0f}, 3, 2);
  const cv::Mat decoded = cv::imdecode(cv::Mat(png), cv::IMREAD_UNCHANGED);
  REQUIRE(decoded.type() == CV_8UC1);
  REQUIRE(decoded.cols == 3);
  REQUIRE(decoded.rows == 2);
  CHECK(decoded.at<uint8_t>(0, 0) == 51);  // round(255 * 0.2)
  CHECK(decoded.at<uint8_t>(0, 1) == 255);
  CHECK(decoded.at<uint8_t>(0, 2) == 255);  // NaN: white
  CHECK(decoded.at<uint8_t>(1, 0) == 128);  // round(127.5)
  CHECK(decoded.at<uint8_t>(1, 1) == 255);  // clamped
  CHECK(decoded.at<uint8_t>(1, 2) == 0);
  CHECK_THROWS_AS(EncodeShadingPng({1.0f}, 2, 1), std::invalid_argument);
}

TEST_CASE("figure tiles: crops, shrinking and the box of the defined pixels", "[figures]") {
  // A 60 x 40 colour image, black except a block at x in [10, 30), y in [5, 25) whose pixel
  // (x, y) is (x, y, 200) in B, G, R.
  cv::Mat image(40, 60, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 5; y < 25; ++y) {
    for (int x = 10; x < 30; ++x) image.at<cv::Vec3b>(y, x) = cv::Vec3b(x, y, 200);
  }
  std::vector<uchar> bytes;
  REQUIRE(cv::imencode(".png", image, bytes));
  const std::string png(bytes.begin(), bytes.end());

  const std::optional<PngContent> content = InspectPng(png);
  REQUIRE(content);
  CHECK(content->width == 60);
  CHECK(content->height == 40);
  REQUIRE(content->non_black);
  CHECK(*content->non_black == PixelBox{10, 5, 30, 25});

  // A crop is the pixels of the box, exactly.
  const std::optional<std::string> tile = CropPngTile(png, PixelBox{12, 6, 20, 10}, 100);
  REQUIRE(tile);
  const cv::Mat crop =
      cv::imdecode(cv::Mat(1, tile->size(), CV_8UC1, (void*)tile->data()), cv::IMREAD_UNCHANGED);
  REQUIRE(crop.cols == 8);
  REQUIRE(crop.rows == 4);
  CHECK(crop.at<cv::Vec3b>(0, 0) == cv::Vec3b(12, 6, 200));
  CHECK(crop.at<cv::Vec3b>(3, 7) == cv::Vec3b(19, 9, 200));
  // A box beyond the image is clipped to it; a longer side above max_side is shrunk to it, by
  // area averaging: 2 x 2 blocks of the block at (10..29, 5..24) average (x + 0.5, y + 0.5).
  const std::optional<std::string> small = CropPngTile(png, PixelBox{10, 5, 90, 25}, 25);
  REQUIRE(small);
  const cv::Mat shrunk =
      cv::imdecode(cv::Mat(1, small->size(), CV_8UC1, (void*)small->data()), cv::IMREAD_UNCHANGED);
  CHECK(shrunk.cols == 25);  // the clipped 50 x 20 box, halved
  CHECK(shrunk.rows == 10);
  const cv::Vec3b first = shrunk.at<cv::Vec3b>(0, 0);
  CHECK(std::abs(first[0] - 10.5) <= 0.5);
  CHECK(std::abs(first[1] - 5.5) <= 0.5);
  // Nothing to crop: no tile; bytes that are no PNG neither decode nor crop.
  CHECK_FALSE(CropPngTile(png, PixelBox{70, 0, 80, 10}, 100));
  CHECK_FALSE(CropPngTile("PNG", PixelBox{0, 0, 1, 1}, 100));
  CHECK_FALSE(InspectPng("not a png"));
  // An all-black image has no defined box.
  const std::vector<uint8_t> black = EncodeShadingPng(std::vector<float>(4, 0.0f), 2, 2);
  const std::optional<PngContent> none = InspectPng(std::string(black.begin(), black.end()));
  REQUIRE(none);
  CHECK_FALSE(none->non_black);
}

TEST_CASE("PNG text: a tEXt chunk round trip, the image unchanged, damage detected", "[figures]") {
  const std::vector<uint8_t> bytes = EncodeShadingPng({0.25f, 0.5f, 0.75f, 1.0f}, 2, 2);
  const std::string png(bytes.begin(), bytes.end());
  const std::string tagged = AddPngText(png, "ssme:face_box", "1 2 3 4");
  CHECK(tagged.size() == png.size() + 12 + 13 + 1 + 7);
  CHECK(FindPngText(tagged, "ssme:face_box") == std::optional<std::string>("1 2 3 4"));
  CHECK_FALSE(FindPngText(tagged, "ssme:face"));
  CHECK_FALSE(FindPngText(png, "ssme:face_box"));
  // Decoders skip the chunk: the same pixels.
  const cv::Mat a = cv::imdecode(cv::Mat(bytes), cv::IMREAD_UNCHANGED);
  const cv::Mat b = cv::imdecode(
      cv::Mat(1, tagged.size(), CV_8UC1, const_cast<char*>(tagged.data())), cv::IMREAD_UNCHANGED);
  REQUIRE_FALSE(b.empty());
  CHECK(cv::norm(a, b, cv::NORM_INF) == 0);
  // A flipped byte in the text fails its CRC; a truncated file has no text.
  std::string damaged = tagged;
  damaged[33 + 8 + 14] ^= 1;
  CHECK_FALSE(FindPngText(damaged, "ssme:face_box"));
  CHECK_FALSE(FindPngText(tagged.substr(0, 40), "ssme:face_box"));
  CHECK_THROWS_AS(AddPngText("not a png", "k", "v"), std::invalid_argument);
  CHECK_THROWS_AS(AddPngText(png, "", "v"), std::invalid_argument);
  CHECK_THROWS_AS(AddPngText(png, "k", std::string("a\0b", 3)), std::invalid_argument);

  // The GT render carries its face box; without one, no text.
  const std::string gt = EncodeGtRenderPng({0.5f, 0.5f, 0.5f, 0.5f}, 2, 2, PixelBox{0, 1, 2, 2});
  CHECK(GtRenderFaceBox(gt) == std::optional<PixelBox>(PixelBox{0, 1, 2, 2}));
  CHECK_FALSE(GtRenderFaceBox(EncodeGtRenderPng({0.5f, 0.5f, 0.5f, 0.5f}, 2, 2, std::nullopt)));
  CHECK_FALSE(GtRenderFaceBox(AddPngText(png, "ssme:face_box", "3 1 2 2")));  // x0 > x1
  CHECK_FALSE(GtRenderFaceBox(AddPngText(png, "ssme:face_box", "0 1 2 2 5")));
}

}  // namespace
}  // namespace ssme

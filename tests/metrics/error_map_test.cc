// Per-pixel error maps (issue 3 item 5): values from a translating plane, files read back.

#include "metrics/error_map.h"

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

}  // namespace
}  // namespace ssme

// ComputeSsmeShared (one GT against M predictions in one pass) against ComputeSsme called once per
// prediction: every field of every result must be the same bits (the doubles compared with ==),
// whatever the other predictions, the thread count and the stride (protocol 2.12: the sums of
// each prediction are reduced in the order of its own evaluation).

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"
#include "metrics/ssme.h"
#include "ssme_scenes.h"

namespace ssme {
namespace {

using test::BigPlane;
using test::Cam;
using test::Grid;
using test::kCx;
using test::kCy;
using test::kF;
using test::kH;
using test::kW;
using test::kZ;
using test::MakeGrid;
using test::MakeSource;
using test::Motion;

constexpr int kFrames = 11;

// Non-rigid motion of the GT surface (rotation in depth, bending, drift).
Eigen::Vector3d GtMotion(const Eigen::Vector3d& x, int t) {
  return Eigen::Vector3d(x.x() + 0.1 * t, x.y() + 0.02 * t * x.x(),
                         kZ + 0.4 * std::sin(x.x() + 0.3 * t) + 0.1 * x.y() * x.y());
}

// The GT motion off by `k` (speed, phase and shape).
Motion Perturbed(double k) {
  return [k](const Eigen::Vector3d& x, int t, int) {
    const Eigen::Vector3d p = GtMotion(x, t);
    return Eigen::Vector3d(p.x() + k * 0.03 * t, p.y() - k * 0.01 * t * x.y(),
                           p.z() + k * 0.2 * std::sin(0.5 * t + x.y()));
  };
}

// Bit equality of two float arrays that may hold NaN (pixels without a value).
bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Every field of `got` (from the shared pass) equals that of `want` (prediction alone), the timing
// excepted.
void CheckSame(const SsmeSequenceResult& got, const SsmeSequenceResult& want) {
  REQUIRE(got.regions.size() == want.regions.size());
  for (size_t r = 0; r < want.regions.size(); ++r) {
    const SsmeRegionResult& g = got.regions[r];
    const SsmeRegionResult& w = want.regions[r];
    INFO("region " << w.name);
    CHECK(g.name == w.name);
    CHECK(g.ssme == w.ssme);
    CHECK(g.ssme_h == w.ssme_h);
    CHECK(g.frames_per_h == w.frames_per_h);
    CHECK(g.windows_used == w.windows_used);
    CHECK(g.coverage == w.coverage);
    CHECK(g.gt_pixels == w.gt_pixels);
    CHECK(g.both_pixels == w.both_pixels);
    CHECK(g.null_reason == w.null_reason);
  }
  CHECK(got.missing_frames == want.missing_frames);
  REQUIRE(got.error_maps.size() == want.error_maps.size());
  for (size_t i = 0; i < want.error_maps.size(); ++i) {
    const ErrorMap& g = got.error_maps[i];
    const ErrorMap& w = want.error_maps[i];
    INFO("error map of frame " << w.frame);
    CHECK(g.frame == w.frame);
    CHECK(g.width == w.width);
    CHECK(g.height == w.height);
    CHECK(SameBits(g.mean_epe, w.mean_epe));
    CHECK(g.windows == w.windows);
    CHECK(g.flow_h == w.flow_h);
    CHECK(SameBits(g.gt_flow, w.gt_flow));
    CHECK(SameBits(g.pred_flow, w.pred_flow));
  }
  CHECK(got.rays_cast == want.rays_cast);
  CHECK(got.gt_rays_cast == want.gt_rays_cast);
  CHECK(got.pixel_windows == want.pixel_windows);
}

// The sequence: a GT with three regions and predictions of every kind the engine tells apart.
struct Scene {
  Scene()
      : gt_grid(BigPlane(13, false)),
        gt(MakeSource(
            gt_grid, kFrames, [](const Eigen::Vector3d& x, int t, int) { return GtMotion(x, t); },
            Cam())) {
    for (const Eigen::Vector3d& x : gt_grid.local) {
      masks.push_back(1u | (x.y() < 0 ? 2u : 4u) | (x.x() > 5 ? 8u : 0u));
    }
    const std::vector<SsmeRegionInput> all = {
        {"face", true}, {"up", true}, {"down", true}, {"right", true}};
    const Grid other = BigPlane(8, true);  // another triangulation and vertex count
    // Half of the image, right of x = -1: partial coverage of every region.
    const Grid half = MakeGrid(6, 9, -1, 8, -8, 8, false);
    PinholeCamera distorted = Cam();
    distorted.distortion.coeffs = {-0.1, 0.01, 0.001, 0, 0, 0, 0, 0};
    const Motion perturbed = Perturbed(1.0);
    // The prediction's screen-space form (u, v, depth) under Cam(): orthographic frames.
    const Motion screen = [](const Eigen::Vector3d& x, int t, int i) {
      const Eigen::Vector3d w = Perturbed(0.5)(x, t, i);
      return Eigen::Vector3d(kF * w.x() / w.z() + kCx, kF * w.y() / w.z() + kCy, w.z());
    };
    // Towards the camera and through it, tilted: carried points behind the camera in some
    // windows (the passes' depth tests).
    const Motion through = [](const Eigen::Vector3d& x, int t, int) {
      return Eigen::Vector3d(x.x(), x.y(), kZ - 2.2 * t + 0.5 * x.x());
    };
    std::vector<std::optional<MeshFrame>> mixed(kFrames);  // camera kinds change frame to frame
    for (int t = 0; t < kFrames; ++t) {
      MeshFrame f;
      f.camera = t % 3 == 0   ? Camera(Cam())
                 : t % 3 == 1 ? Camera(distorted)
                              : Camera(OrthographicCamera{});
      for (size_t i = 0; i < other.local.size(); ++i) {
        const int vertex = static_cast<int>(i);
        f.vertices.push_back((t % 3 == 2 ? screen(other.local[i], t, vertex)
                                         : Perturbed(2.0)(other.local[i], t, vertex))
                                 .cast<float>());
      }
      mixed[t] = std::move(f);
    }
    sources.push_back(MakeSource(gt_grid, kFrames, perturbed, Cam()));  // 0: perturbed
    names.push_back("perturbed");
    sources.push_back(MakeSource(other, kFrames, Perturbed(-1.5), Cam(), {2, 5}));
    names.push_back("missing frames, other triangulation");
    sources.push_back(MakeSource(half, kFrames, Perturbed(0.7), distorted));
    names.push_back("other vertex count, a region it does not model, distorted camera");
    sources.push_back(MakeSource(other, kFrames, screen, OrthographicCamera{}));
    names.push_back("orthographic");
    sources.push_back(InMemoryFrameSource(other.tris, std::move(mixed)));
    names.push_back("camera kinds mixed over the windows");
    sources.push_back(MakeSource(other, kFrames, through, Cam()));
    names.push_back("through the camera");
    for (size_t m = 0; m < sources.size(); ++m) {
      std::vector<SsmeRegionInput> regions = all;
      if (m == 2) regions[2].declared_by_prediction = false;  // "down"
      predictions.push_back({&sources[m], regions});
    }
    predictions.push_back({&gt, all});  // the GT's own source: one frame source read twice
    names.push_back("the GT itself");
  }

  SsmeSequenceResult Alone(size_t m, const SsmeOptions& options) const {
    SsmeInput input;
    input.gt = &gt;
    input.pred = predictions[m].source;
    input.width = kW;
    input.height = kH;
    input.gt_vertex_regions = masks;
    input.regions = predictions[m].regions;
    return ComputeSsme(input, options);
  }
  std::vector<SsmeSequenceResult> Shared(const std::vector<SsmePrediction>& list,
                                         const SsmeOptions& options) const {
    return ComputeSsmeShared(gt, list, kW, kH, masks, options);
  }

  Grid gt_grid;
  InMemoryFrameSource gt;
  std::vector<uint32_t> masks;
  std::vector<InMemoryFrameSource> sources;
  std::vector<SsmePrediction> predictions;
  std::vector<std::string> names;
};

TEST_CASE("one shared pass equals a ComputeSsme call per prediction", "[ssme]") {
  const Scene scene;
  const int threads = GENERATE(1, 2);
  const int stride = GENERATE(1, 2);
  const int nh = GENERATE(4, 9);  // one chunk of windows; two, the second partly masked
  INFO("threads " << threads << ", stride " << stride << ", N_H " << nh);
  SsmeOptions options;
  options.num_windows = nh;
  options.num_threads = threads;
  options.stride = stride;
  options.error_map_frames = {0, 3, kFrames - 1};  // frames with maps take the general pass
  options.flow_h = 2;
  const std::vector<SsmeSequenceResult> shared = scene.Shared(scene.predictions, options);
  REQUIRE(shared.size() == scene.predictions.size());
  std::vector<SsmeSequenceResult> alone;
  for (size_t m = 0; m < scene.predictions.size(); ++m) {
    INFO("prediction " << m << ": " << scene.names[m]);
    alone.push_back(scene.Alone(m, options));
    CheckSame(shared[m], alone[m]);
  }

  // Not vacuous: the predictions differ, and each exercises what it is there for.
  REQUIRE(alone[0].regions[0].ssme.has_value());
  CHECK(*alone[0].regions[0].ssme > 0.05);
  CHECK(alone[0].regions[0].coverage == 1.0);
  CHECK(alone[1].missing_frames == std::vector<size_t>{2, 5});
  CHECK(alone[1].regions[0].frames_per_h[0] < kFrames - 1);
  CHECK(alone[2].regions[2].null_reason == "not modelled by the prediction");
  CHECK(alone[2].regions[0].coverage > 0.3);
  CHECK(alone[2].regions[0].coverage < 0.8);
  REQUIRE(alone[2].regions[1].ssme.has_value() == (alone[2].regions[1].coverage >= 0.5));
  CHECK(alone[3].regions[0].ssme != alone[0].regions[0].ssme);
  CHECK(alone[4].regions[0].ssme.has_value());
  CHECK(alone[5].regions[0].both_pixels > 0);
  REQUIRE(alone[6].regions[0].ssme.has_value());
  CHECK(*alone[6].regions[0].ssme < 1e-5);  // the GT against itself
  for (size_t m = 0; m < alone.size(); ++m) {
    REQUIRE(alone[m].error_maps.size() == 3);
    CHECK(alone[m].error_maps[1].flow_h == 2);
  }
  // Some pixels of "through the camera" keep only part of their windows.
  int partly = 0;
  for (const ErrorMap& map : alone[5].error_maps) {
    const int hmax = std::min(nh, kFrames - 1 - map.frame);
    for (int n : map.windows) partly += n > 0 && n < hmax;
  }
  CHECK(partly > 20);

  SECTION("without error maps: every prediction in the fused pass") {
    SsmeOptions fused = options;
    fused.error_map_frames.clear();
    const std::vector<SsmeSequenceResult> results = scene.Shared(scene.predictions, fused);
    for (size_t m = 0; m < scene.predictions.size(); ++m) {
      INFO("prediction " << m << ": " << scene.names[m]);
      CheckSame(results[m], scene.Alone(m, fused));
    }
  }
  SECTION("a subset in another order gives the same results") {
    const std::vector<size_t> order = {5, 2, 0};
    std::vector<SsmePrediction> subset;
    for (size_t m : order) subset.push_back(scene.predictions[m]);
    const std::vector<SsmeSequenceResult> results = scene.Shared(subset, options);
    REQUIRE(results.size() == order.size());
    for (size_t i = 0; i < order.size(); ++i) {
      INFO("prediction " << order[i] << ": " << scene.names[order[i]]);
      CheckSame(results[i], alone[order[i]]);
    }
  }
}

TEST_CASE("shared pass: inputs", "[ssme]") {
  const Scene scene;
  SsmeOptions options;
  options.num_windows = 3;
  SECTION("no prediction: no result") { CHECK(scene.Shared({}, options).empty()); }
  SECTION("the first bad prediction in order is named by its index") {
    const Grid g = BigPlane();
    const Motion bad = [](const Eigen::Vector3d& x, int t, int i) {
      Eigen::Vector3d p = GtMotion(x, t);
      if (t == 3 && i == 7) p.x() = std::nan("");
      return p;
    };
    const InMemoryFrameSource broken = MakeSource(g, kFrames, bad, Cam());
    std::vector<SsmePrediction> list = scene.predictions;
    list.insert(list.begin() + 1, SsmePrediction{&broken, list[0].regions});
    for (const int threads : {1, 2}) {
      options.num_threads = threads;
      CHECK_THROWS_WITH(scene.Shared(list, options), Catch::Contains("prediction 1 frame 000003") &&
                                                         Catch::Contains("vertex 7"));
    }
    const InMemoryFrameSource short_source = MakeSource(g, kFrames - 1, Perturbed(1.0), Cam());
    list[3].source = &short_source;
    CHECK_THROWS_AS(scene.Shared(list, options), InputError);
    CHECK_THROWS_WITH(scene.Shared(list, options),
                      Catch::Contains("prediction 3 has 10 frame slots"));
  }
  SECTION("predictions listing other regions") {
    std::vector<SsmePrediction> list = {scene.predictions[0], scene.predictions[1]};
    list[1].regions.pop_back();
    CHECK_THROWS_AS(scene.Shared(list, options), std::invalid_argument);
  }
}

}  // namespace
}  // namespace ssme

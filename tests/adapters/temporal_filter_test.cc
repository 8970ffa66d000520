#include "adapters/temporal_filter.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "core/error.h"

namespace ssme {
namespace {

PinholeCamera TestCamera() {
  PinholeCamera camera;
  camera.fx = 1200;
  camera.fy = 1180;
  camera.cx = 500;
  camera.cy = 380;
  camera.distortion.coeffs = {0.05, -0.01, 0.001, -0.0005, 0, 0, 0, 0};
  camera.cam_from_world.rotation =
      Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
  camera.cam_from_world.translation = {10, -5, 800};
  return camera;
}

// World point whose (u, v, z_c) under `camera` is `uvd`.
Eigen::Vector3f Unproject(const PinholeCamera& camera, const Eigen::Vector3d& uvd) {
  Eigen::Vector3d direction;
  REQUIRE(camera.ViewRay(uvd.head<2>(), &direction));
  return (camera.cam_from_world.Inverse() * (uvd.z() * direction)).cast<float>();
}

Eigen::Vector3d ToUvd(const Camera& camera, const Eigen::Vector3f& x) {
  const Eigen::Vector3d view = ToView(camera, x.cast<double>());
  Eigen::Vector2d pixel;
  REQUIRE(ProjectView(camera, view, &pixel));
  return {pixel.x(), pixel.y(), view.z()};
}

// Weighted mean offset sum w_j j / sum w_j over the j with frame t + j available.
double MeanOffset(double sigma, int t, int num_frames, int missing = -1) {
  const std::vector<double> w = TemporalKernel(sigma);
  const int r = TemporalKernelRadius(sigma);
  double num = 0, den = 0;
  for (int j = -r; j <= r; ++j) {
    if (t + j < 0 || t + j >= num_frames || t + j == missing) continue;
    num += w[j + r] * j;
    den += w[j + r];
  }
  return num / den;
}

TEST_CASE("Temporal kernel: radius ceil(3 sigma), Gaussian weights") {
  CHECK(TemporalKernelRadius(1) == 3);
  CHECK(TemporalKernelRadius(1.5) == 5);
  CHECK(TemporalKernelRadius(0.3) == 1);
  const std::vector<double> w = TemporalKernel(2);
  REQUIRE(w.size() == 13);
  CHECK(w[6] == 1);
  CHECK(w[8] == Approx(std::exp(-0.5)));
  CHECK(w[0] == Approx(std::exp(-4.5)));
  CHECK_THROWS_AS(TemporalKernel(0), InputError);
  CHECK_THROWS_AS(TemporalKernel(-1), InputError);
}

TEST_CASE("Temporal filter keeps a constant-velocity track; ends shift by the kernel's mean lag") {
  const PinholeCamera camera = TestCamera();
  const int num_frames = 20, missing = 12;
  const double sigma = 1.5;
  const Eigen::Vector3d start(420, 300, 750), velocity(3.5, -2.25, 4);
  const std::vector<Eigen::Vector3d> offsets = {{0, 0, 0}, {60, 10, 20}, {-40, 70, -30}};
  std::vector<std::optional<MeshFrame>> frames(num_frames);
  for (int t = 0; t < num_frames; ++t) {
    if (t == missing) continue;
    MeshFrame frame;
    frame.camera = camera;
    for (const auto& o : offsets)
      frame.vertices.push_back(Unproject(camera, start + o + t * velocity));
    frames[t] = frame;
  }
  auto base = std::make_shared<InMemoryFrameSource>(std::vector<Triangle>{{0, 1, 2}}, frames);
  const auto filtered = MakeTemporalFilter(base, sigma);
  const int r = TemporalKernelRadius(sigma);
  CHECK_FALSE(filtered->HasFrame(missing));
  CHECK_THROWS_AS(filtered->LoadFrame(missing), InputError);
  for (int t = 0; t < num_frames; ++t) {
    if (t == missing) continue;
    const MeshFrame out = filtered->LoadFrame(t);
    const bool interior = t >= r && t + r < num_frames && std::abs(t - missing) > r;
    const double lag = interior ? 0.0 : MeanOffset(sigma, t, num_frames, missing);
    if (interior) CHECK(lag == 0);
    for (size_t i = 0; i < offsets.size(); ++i) {
      const Eigen::Vector3d expected = start + offsets[i] + (t + lag) * velocity;
      const Eigen::Vector3d got = ToUvd(out.camera, out.vertices[i]);
      INFO("t = " << t << ", vertex " << i << ", lag " << lag);
      CHECK((got.head<2>() - expected.head<2>()).norm() < 1e-3);  // px
      CHECK(std::abs(got.z() - expected.z()) < 1e-3);             // mm
      if (interior) CHECK((out.vertices[i] - frames[t]->vertices[i]).norm() < 1e-3f);
    }
  }
  // The ends really are shifted (the check above is not vacuous).
  CHECK(MeanOffset(sigma, 0, num_frames) > 0.5);
}

TEST_CASE("Temporal filter reduces i.i.d. jitter by sqrt(sum w^2) / sum w") {
  const int num_frames = 15, num_vertices = 20000;
  const double sigma = 2, noise = 0.8;
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0, noise);
  OrthographicCamera ortho;
  ortho.A << 2, 0, 0, 0, 2, 0, 0, 0, 1;
  ortho.b = {100, 50, 0};
  const PinholeCamera pinhole = TestCamera();
  for (int use_pinhole = 0; use_pinhole < 2; ++use_pinhole) {
    std::vector<std::optional<MeshFrame>> frames(num_frames);
    for (int t = 0; t < num_frames; ++t) {
      MeshFrame frame;
      if (use_pinhole) {
        frame.camera = pinhole;
      } else {
        frame.camera = ortho;
      }
      for (int i = 0; i < num_vertices; ++i) {
        const Eigen::Vector3d uvd(300 + (i % 100) * 3 + gauss(rng),
                                  200 + (i / 100) * 2 + gauss(rng), 700 + gauss(rng));
        if (use_pinhole) {
          frame.vertices.push_back(Unproject(pinhole, uvd));
        } else {
          frame.vertices.push_back((ortho.A.inverse() * (uvd - ortho.b)).cast<float>());
        }
      }
      frames[t] = frame;
    }
    auto base = std::make_shared<InMemoryFrameSource>(std::vector<Triangle>{{0, 1, 2}}, frames);
    const auto filtered = MakeTemporalFilter(base, sigma);
    const std::vector<double> w = TemporalKernel(sigma);
    for (int t : {7, 0}) {
      // Expected factor over the available window (t = 7: the full kernel; t = 0: one side).
      const int r = TemporalKernelRadius(sigma);
      double sum = 0, sum2 = 0;
      for (int j = -r; j <= r; ++j) {
        if (t + j < 0 || t + j >= num_frames) continue;
        sum += w[j + r];
        sum2 += w[j + r] * w[j + r];
      }
      const double factor = std::sqrt(sum2) / sum;
      const MeshFrame out = filtered->LoadFrame(t);
      const MeshFrame raw = base->LoadFrame(t);
      double var_out = 0, var_in = 0;
      for (int i = 0; i < num_vertices; ++i) {
        const Eigen::Vector3d clean(300 + (i % 100) * 3, 200 + (i / 100) * 2, 700);
        var_out += (ToUvd(out.camera, out.vertices[i]).head<2>() - clean.head<2>()).squaredNorm();
        var_in += (ToUvd(raw.camera, raw.vertices[i]).head<2>() - clean.head<2>()).squaredNorm();
      }
      const double ratio = std::sqrt(var_out / var_in);
      INFO("pinhole " << use_pinhole << ", t " << t << ": ratio " << ratio << ", expected "
                      << factor);
      CHECK(ratio == Approx(factor).epsilon(0.03));
      if (t == 7) CHECK(factor < 0.4);
    }
  }
}

TEST_CASE("Temporal filter rejects mixed camera models") {
  MeshFrame a{{Eigen::Vector3f(0, 0, 1000)}, PinholeCamera{}};
  MeshFrame b{{Eigen::Vector3f(0, 0, 1000)}, OrthographicCamera{}};
  auto base = std::make_shared<InMemoryFrameSource>(std::vector<Triangle>{},
                                                    std::vector<std::optional<MeshFrame>>{a, b});
  REQUIRE_THROWS_WITH(MakeTemporalFilter(base, 1)->LoadFrame(0),
                      Catch::Contains("different camera models"));
}

}  // namespace
}  // namespace ssme

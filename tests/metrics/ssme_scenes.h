#pragma once

// Scenes of the SSME tests (ssme_test.cc, ssme_shared_test.cc): planes under a pinhole camera with
// f = 128 at depth 16 (one pixel = 1/8 world unit, so grid vertices and translations are exact in
// float) on a 64 x 48 image, moved frame by frame into in-memory frame sources.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/sequence.h"

namespace ssme::test {

inline constexpr int kW = 64, kH = 48;
inline constexpr double kF = 128, kCx = 31.5, kCy = 23.5, kZ = 16;

inline PinholeCamera Cam() {
  PinholeCamera c;
  c.fx = c.fy = kF;
  c.cx = kCx;
  c.cy = kCy;
  return c;
}

struct Grid {
  std::vector<Eigen::Vector3d> local;  // (x, y, 0) on the plane
  std::vector<Triangle> tris;
};

// nx x ny vertices over [x0, x1] x [y0, y1]; `flip` picks the other cell diagonal.
inline Grid MakeGrid(int nx, int ny, double x0, double x1, double y0, double y1, bool flip = false,
                     uint32_t first = 0) {
  Grid g;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      g.local.emplace_back(x0 + (x1 - x0) * i / (nx - 1), y0 + (y1 - y0) * j / (ny - 1), 0);
    }
  }
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const uint32_t a = first + j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      if (flip) {
        g.tris.push_back({a, b, c});
        g.tris.push_back({b, d, c});
      } else {
        g.tris.push_back({a, b, d});
        g.tris.push_back({a, d, c});
      }
    }
  }
  return g;
}

inline Grid Concat(const Grid& a, const Grid& b) {
  Grid g = a;
  const uint32_t n = static_cast<uint32_t>(a.local.size());
  g.local.insert(g.local.end(), b.local.begin(), b.local.end());
  for (Triangle t : b.tris) g.tris.push_back({t[0] + n, t[1] + n, t[2] + n});
  return g;
}

using Motion = std::function<Eigen::Vector3d(const Eigen::Vector3d& local, int t, int vertex)>;

// A source of F frames: vertex i at frame t = motion(local_i, t, i), all with `camera`;
// frames listed in `missing` are absent.
inline InMemoryFrameSource MakeSource(const Grid& grid, int frames, const Motion& motion,
                                      const Camera& camera, const std::vector<int>& missing = {}) {
  std::vector<std::optional<MeshFrame>> out(frames);
  for (int t = 0; t < frames; ++t) {
    if (std::find(missing.begin(), missing.end(), t) != missing.end()) continue;
    MeshFrame f;
    f.camera = camera;
    for (size_t i = 0; i < grid.local.size(); ++i) {
      f.vertices.push_back(motion(grid.local[i], t, static_cast<int>(i)).cast<float>());
    }
    out[t] = std::move(f);
  }
  return InMemoryFrameSource(grid.tris, std::move(out));
}

// A plane at depth kZ translating along x by `px` pixels per frame (plus `offset` in world).
inline Motion Translate(double px, Eigen::Vector3d offset = Eigen::Vector3d::Zero()) {
  return [=](const Eigen::Vector3d& x, int t, int) -> Eigen::Vector3d {
    return Eigen::Vector3d(x.x() + t * px * kZ / kF, x.y(), kZ) + offset;
  };
}

// A plane that covers the whole image for moderate motions.
inline Grid BigPlane(int n = 9, bool flip = false) { return MakeGrid(n, n, -8, 8, -8, 8, flip); }

inline Motion Rotate(double omega) {
  return [=](const Eigen::Vector3d& x, int t, int) {
    const double a = omega * t;
    return Eigen::Vector3d(std::cos(a) * x.x() - std::sin(a) * x.y(),
                           std::sin(a) * x.x() + std::cos(a) * x.y(), kZ);
  };
}

}  // namespace ssme::test

#include "metrics/raycast.h"

#include <embree3/rtcore.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>

#if defined(__SSE__) || defined(__x86_64__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#define SSME_HAVE_MXCSR 1
#endif

namespace ssme {
namespace {

constexpr int kTile = 8;

RTCDevice Device() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice("verbose=0");
    if (d == nullptr) throw std::runtime_error("Embree: rtcNewDevice failed");
    return d;
  }();
  return device;
}

void CheckEmbree(const char* what) {
  const RTCError error = rtcGetDeviceError(Device());
  if (error != RTC_ERROR_NONE) {
    throw std::runtime_error(std::string("Embree error ") + std::to_string(error) + " in " + what);
  }
}

// Flush-to-zero / denormals-are-zero for the calling thread while in scope (Embree's advice for
// ray traversal performance); restores the caller's mode.
class ScopedFtzDaz {
 public:
  ScopedFtzDaz() {
#ifdef SSME_HAVE_MXCSR
    saved_ = _mm_getcsr();
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
#endif
  }
  ~ScopedFtzDaz() {
#ifdef SSME_HAVE_MXCSR
    _mm_setcsr(saved_);
#endif
  }

 private:
  unsigned int saved_ = 0;
};

int Threads(int num_threads) { return num_threads > 0 ? num_threads : omp_get_max_threads(); }

// Samples of the grid whose pixel lies in [umin, umax] x [vmin, vmax].
SampleRect RectFromPixelBox(const SampleGrid& grid, double umin, double umax, double vmin,
                            double vmax) {
  auto first = [&](double lo, int n) {
    const double a = std::ceil((lo - grid.offset) / grid.stride);
    return static_cast<int>(std::clamp(a, 0.0, static_cast<double>(n)));
  };
  auto last = [&](double hi, int n) {  // one past
    const double a = std::floor((hi - grid.offset) / grid.stride) + 1;
    return static_cast<int>(std::clamp(a, 0.0, static_cast<double>(n)));
  };
  SampleRect rect;
  if (!(umin <= umax) || !(vmin <= vmax)) return rect;  // also NaN
  rect.a0 = first(umin, grid.cols);
  rect.a1 = last(umax, grid.cols);
  rect.b0 = first(vmin, grid.rows);
  rect.b1 = last(vmax, grid.rows);
  return rect;
}

}  // namespace

SampleGrid::SampleGrid(int image_width, int image_height, int stride_in)
    : image_width(image_width), image_height(image_height), stride(stride_in) {
  if (stride < 1) throw std::invalid_argument("SampleGrid: stride must be >= 1");
  offset = (stride - 1) / 2.0;
  auto count = [&](int n) {
    if (n <= 0) return 0;
    return static_cast<int>(std::floor((n - 1 - offset) / stride)) + 1;
  };
  cols = count(image_width);
  rows = count(image_height);
}

ViewScene::ViewScene(const std::vector<Eigen::Vector3f>& view_vertices,
                     const std::vector<Triangle>& triangles) {
  min_.setConstant(std::numeric_limits<double>::infinity());
  max_ = -min_;
  nmin_.setConstant(std::numeric_limits<double>::infinity());
  nmax_ = -nmin_;
  all_in_front_ = true;
  for (const Eigen::Vector3f& v : view_vertices) {
    const Eigen::Vector3d p = v.cast<double>();
    min_ = min_.cwiseMin(p);
    max_ = max_.cwiseMax(p);
    if (p.z() > 0) {
      const Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
      nmin_ = nmin_.cwiseMin(n);
      nmax_ = nmax_.cwiseMax(n);
    } else {
      all_in_front_ = false;
    }
  }
  empty_ = view_vertices.empty() || triangles.empty();
  if (empty_) return;

  RTCDevice device = Device();
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_MEDIUM);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               view_vertices.size()));
  auto* indices = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), triangles.size()));
  CheckEmbree("rtcSetNewGeometryBuffer");
  for (size_t i = 0; i < view_vertices.size(); ++i) {
    for (int c = 0; c < 3; ++c) vertices[3 * i + c] = view_vertices[i][c];
  }
  for (size_t i = 0; i < triangles.size(); ++i) {
    for (int c = 0; c < 3; ++c) indices[3 * i + c] = triangles[i][c];
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene);
  CheckEmbree("rtcCommitScene");
  scene_ = scene;
}

ViewScene::~ViewScene() {
  if (scene_ != nullptr) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

const std::vector<Eigen::Vector2f>& RayTable::Get(const PinholeCamera& camera,
                                                  const SampleGrid& grid, int num_threads) {
  std::array<double, 12> key{camera.fx, camera.fy, camera.cx, camera.cy};
  std::copy(camera.distortion.coeffs.begin(), camera.distortion.coeffs.end(), key.begin() + 4);
  if (key == key_ && key_cols_ == grid.cols && key_rows_ == grid.rows &&
      key_stride_ == grid.stride) {
    return table_;
  }
  table_.assign(grid.Size(), Eigen::Vector2f::Zero());
  const float nan = std::numeric_limits<float>::quiet_NaN();
#pragma omp parallel for schedule(dynamic) num_threads(Threads(num_threads))
  for (int b = 0; b < grid.rows; ++b) {
    for (int a = 0; a < grid.cols; ++a) {
      Eigen::Vector3d direction;
      Eigen::Vector2f& entry = table_[grid.Index(a, b)];
      if (camera.ViewRay({grid.U(a), grid.V(b)}, &direction)) {
        entry = direction.head<2>().cast<float>();
      } else {
        entry.setConstant(nan);
      }
    }
  }
  key_ = key;
  key_cols_ = grid.cols;
  key_rows_ = grid.rows;
  key_stride_ = grid.stride;
  return table_;
}

CastStats CastRays(const ViewScene& scene, const Camera& camera, const SampleGrid& grid,
                   RayTable* ray_table, int num_threads, std::vector<RayHit>* hits,
                   const CastMask& only_where) {
  CastStats stats;
  if (hits->size() != grid.Size()) throw std::invalid_argument("CastRays: hits has wrong size");
  if (scene.empty()) return stats;

  const auto* pinhole = std::get_if<PinholeCamera>(&camera);
  const std::vector<Eigen::Vector2f>* table = nullptr;
  bool use_normalized_box = false;
  Eigen::Vector2f nlo, nhi;
  const SampleRect full{0, grid.cols, 0, grid.rows};
  if (pinhole != nullptr) {
    if (!pinhole->distortion.IsZero()) {
      table = &ray_table->Get(*pinhole, grid, num_threads);
      stats.rect = full;
      if (scene.all_in_front()) {
        // One pixel of margin, in normalized units.
        const Eigen::Vector2d margin(1.0 / std::abs(pinhole->fx), 1.0 / std::abs(pinhole->fy));
        nlo = (scene.normalized_min() - margin).cast<float>();
        nhi = (scene.normalized_max() + margin).cast<float>();
        use_normalized_box = true;
      }
    } else if (scene.all_in_front()) {
      const double u0 = pinhole->fx * scene.normalized_min().x() + pinhole->cx;
      const double u1 = pinhole->fx * scene.normalized_max().x() + pinhole->cx;
      const double v0 = pinhole->fy * scene.normalized_min().y() + pinhole->cy;
      const double v1 = pinhole->fy * scene.normalized_max().y() + pinhole->cy;
      stats.rect = RectFromPixelBox(grid, std::min(u0, u1) - 1, std::max(u0, u1) + 1,
                                    std::min(v0, v1) - 1, std::max(v0, v1) + 1);
    } else {
      stats.rect = full;
    }
  } else {
    stats.rect = RectFromPixelBox(grid, scene.min().x() - 1, scene.max().x() + 1,
                                  scene.min().y() - 1, scene.max().y() + 1);
  }
  const RayHit* need = nullptr;
  if (only_where.hits != nullptr) {
    if (only_where.hits->size() != grid.Size()) {
      throw std::invalid_argument("CastRays: mask has wrong size");
    }
    need = only_where.hits->data();
    stats.rect.a0 = std::max(stats.rect.a0, only_where.rect.a0);
    stats.rect.a1 = std::min(stats.rect.a1, only_where.rect.a1);
    stats.rect.b0 = std::max(stats.rect.b0, only_where.rect.b0);
    stats.rect.b1 = std::min(stats.rect.b1, only_where.rect.b1);
  }
  const SampleRect rect = stats.rect;
  if (rect.Empty()) return stats;

  const int tiles_y = (rect.b1 - rect.b0 + kTile - 1) / kTile;
  const float ortho_z = static_cast<float>(scene.min().z() - 1.0);
  RTCScene rtc_scene = static_cast<RTCScene>(scene.handle());
  RayHit* out = hits->data();
  uint64_t rays = 0;
  // An undistorted pinhole ray's x' depends on the column only and y' on the row only.
  std::vector<float> column_dx, row_dy;
  if (pinhole != nullptr && table == nullptr) {
    column_dx.resize(rect.a1);
    row_dy.resize(rect.b1);
    for (int a = rect.a0; a < rect.a1; ++a) {
      column_dx[a] = static_cast<float>((grid.U(a) - pinhole->cx) / pinhole->fx);
    }
    for (int b = rect.b0; b < rect.b1; ++b) {
      row_dy[b] = static_cast<float>((grid.V(b) - pinhole->cy) / pinhole->fy);
    }
  }

#pragma omp parallel num_threads(Threads(num_threads)) reduction(+ : rays)
  {
    ScopedFtzDaz ftz;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    // Embree reads a ray's origin, direction, tnear, time, mask and flags and writes only tfar
    // and the hit: the fields common to every ray are set once per thread, and a ray then costs
    // its direction (or orthographic origin), tfar and geomID (cast -2-3% on bench_ssme).
    alignas(64) RTCRayHit stream[kTile * kTile];
    uint32_t target[kTile * kTile];
    for (RTCRayHit& r : stream) {
      r.ray.org_x = r.ray.org_y = r.ray.org_z = 0.0f;
      r.ray.dir_x = r.ray.dir_y = 0.0f;
      r.ray.dir_z = 1.0f;
      r.ray.tnear = 0.0f;
      r.ray.time = 0.0f;
      r.ray.mask = 0xFFFFFFFFu;  // Debian's Embree is built with ray masks
      r.ray.id = static_cast<unsigned>(&r - stream);
      r.ray.flags = 0;
      r.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      if (pinhole == nullptr) r.ray.org_z = ortho_z;
    }

    // One work item per row of tiles: the threads then write disjoint rows of `hits`, never
    // neighbouring pixels of one cache line (items of 4 tiles made the 2-thread cast 1.5x).
#pragma omp for schedule(dynamic, 1)
    for (int tile_row = 0; tile_row < tiles_y; ++tile_row) {
      const int tb = rect.b0 + tile_row * kTile;
      const int eb = std::min(tb + kTile, rect.b1);
      for (int ta = rect.a0; ta < rect.a1; ta += kTile) {
        const int ea = std::min(ta + kTile, rect.a1);
        unsigned n = 0;
        for (int b = tb; b < eb; ++b) {
          for (int a = ta; a < ea; ++a) {
            const size_t index = grid.Index(a, b);
            if (need != nullptr && need[index].prim == kNoHit) {
              out[index] = RayHit{};
              continue;
            }
            RTCRayHit& r = stream[n];
            if (pinhole == nullptr) {
              r.ray.org_x = static_cast<float>(grid.U(a));
              r.ray.org_y = static_cast<float>(grid.V(b));
            } else if (table != nullptr) {
              const Eigen::Vector2f& d = (*table)[index];
              // NaN (undistortion failed) fails both comparisons: a miss without a ray.
              const bool inside = use_normalized_box ? (d.x() >= nlo.x() && d.x() <= nhi.x() &&
                                                        d.y() >= nlo.y() && d.y() <= nhi.y())
                                                     : (d.x() == d.x() && d.y() == d.y());
              if (!inside) {
                out[index] = RayHit{};
                continue;
              }
              r.ray.dir_x = d.x();
              r.ray.dir_y = d.y();
            } else {
              r.ray.dir_x = column_dx[a];
              r.ray.dir_y = row_dy[b];
            }
            r.ray.tfar = std::numeric_limits<float>::infinity();
            r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            target[n] = static_cast<uint32_t>(index - grid.Index(ta, tb));
            ++n;
          }
        }
        if (n == 0) continue;
        rtcIntersect1M(rtc_scene, &context, stream, n, sizeof(RTCRayHit));
        rays += n;
        RayHit* tile_out = out + grid.Index(ta, tb);
        for (unsigned i = 0; i < n; ++i) {
          const RTCRayHit& r = stream[i];
          RayHit& h = tile_out[target[i]];
          if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            h = RayHit{};
          } else {
            h.prim = r.hit.primID;
            h.u = r.hit.u;
            h.v = r.hit.v;
          }
        }
      }
    }
  }
  stats.rays = rays;
  return stats;
}

}  // namespace ssme

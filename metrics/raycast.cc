#include "metrics/raycast.h"

#include <embree3/rtcore.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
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
constexpr int kLanes = 16;  // rays per SOA packet (RTCRayHit16)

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

void ViewScene::SetBounds(const std::vector<Eigen::Vector3f>& view_vertices) {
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
}

ViewScene::ViewScene(const std::vector<Eigen::Vector3f>& view_vertices,
                     const std::vector<Triangle>& triangles, Updates updates)
    : num_vertices_(view_vertices.size()), refittable_(updates == Updates::kRefit) {
  SetBounds(view_vertices);
  empty_ = view_vertices.empty() || triangles.empty();
  if (empty_) return;

  RTCDevice device = Device();
  RTCScene scene = rtcNewScene(device);
  // Embree refits only a geometry's own BVH, which exists in the two-level structure of scene
  // quality low (rtcSetGeometryBuildQuality(3)).
  rtcSetSceneFlags(scene, refittable_ ? RTC_SCENE_FLAG_DYNAMIC : RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(scene, refittable_ ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geometry,
                             refittable_ ? RTC_BUILD_QUALITY_REFIT : RTC_BUILD_QUALITY_MEDIUM);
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
  rtcReleaseGeometry(geometry);  // the scene holds it
  rtcCommitScene(scene);
  CheckEmbree("rtcCommitScene");
  scene_ = scene;
  geometry_ = geometry;
}

void ViewScene::Refit(const std::vector<Eigen::Vector3f>& view_vertices) {
  if (!refittable_) throw std::logic_error("ViewScene::Refit: the scene was built without kRefit");
  if (view_vertices.size() != num_vertices_) {
    throw std::invalid_argument("ViewScene::Refit: " + std::to_string(view_vertices.size()) +
                                " vertices, the scene has " + std::to_string(num_vertices_));
  }
  SetBounds(view_vertices);
  if (empty_) return;
  auto geometry = static_cast<RTCGeometry>(geometry_);
  auto* vertices =
      static_cast<float*>(rtcGetGeometryBufferData(geometry, RTC_BUFFER_TYPE_VERTEX, 0));
  for (size_t i = 0; i < num_vertices_; ++i) {
    for (int c = 0; c < 3; ++c) vertices[3 * i + c] = view_vertices[i][c];
  }
  rtcUpdateGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(geometry);
  rtcCommitScene(static_cast<RTCScene>(scene_));
  CheckEmbree("rtcCommitScene (refit)");
}

ViewScene::~ViewScene() {
  if (scene_ != nullptr) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

const ViewScene& TrackedScene::Update(const std::vector<Eigen::Vector3f>& view_vertices) {
  // The refit computes the vertices' box, which decides whether the frame needs a build instead
  // (a refit wasted on such a rare frame costs less than a second pass over the vertices).
  auto extent_of = [&](const ViewScene& scene) {
    return view_vertices.empty() ? Eigen::Vector3d::Zero().eval()
                                 : (scene.max() - scene.min()).eval();
  };
  bool rebuild = !scene_.has_value() || since_build_ >= kRebuildFrames;
  if (!rebuild) {
    scene_->Refit(view_vertices);
    const Eigen::Vector3d extent = extent_of(*scene_);
    for (int c = 0; c < 3 && !rebuild; ++c) {
      // Written so that a zero extent (a flat or collapsed mesh) on either side asks for a build
      // unless both are zero.
      rebuild = extent[c] > 2 * built_extent_[c] || built_extent_[c] > 2 * extent[c];
    }
  }
  if (rebuild) {
    scene_.reset();
    scene_.emplace(view_vertices, triangles_, ViewScene::Updates::kRefit);
    built_extent_ = extent_of(*scene_);
    since_build_ = 1;
    ++builds_;
  } else {
    ++since_build_;
    ++refits_;
  }
  return *scene_;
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

// Named, not anonymous: PairCast::Streams (external linkage) holds TileStreams, and GCC warns
// about such fields (-Wsubobject-linkage) when this file is part of a unity build.
namespace raycast_internal {

// The rays of one mesh for one cast (the contract of CastRays in raycast.h), fixed before the
// parallel loop.
class MeshRays {
 public:
  MeshRays(const ViewScene& scene, const Camera& camera, const SampleGrid& grid,
           RayTable* ray_table, int num_threads)
      : grid_(grid), scene_(static_cast<RTCScene>(scene.handle())) {
    if (scene.empty()) return;  // rect_ stays empty
    pinhole_ = std::get_if<PinholeCamera>(&camera);
    const SampleRect full{0, grid.cols, 0, grid.rows};
    if (pinhole_ != nullptr) {
      if (!pinhole_->distortion.IsZero()) {
        table_ = ray_table->Get(*pinhole_, grid, num_threads).data();
        rect_ = full;
        if (scene.all_in_front()) {
          // One pixel of margin, in normalized units.
          const Eigen::Vector2d margin(1.0 / std::abs(pinhole_->fx), 1.0 / std::abs(pinhole_->fy));
          nlo_ = (scene.normalized_min() - margin).cast<float>();
          nhi_ = (scene.normalized_max() + margin).cast<float>();
          use_normalized_box_ = true;
        }
      } else if (scene.all_in_front()) {
        const double u0 = pinhole_->fx * scene.normalized_min().x() + pinhole_->cx;
        const double u1 = pinhole_->fx * scene.normalized_max().x() + pinhole_->cx;
        const double v0 = pinhole_->fy * scene.normalized_min().y() + pinhole_->cy;
        const double v1 = pinhole_->fy * scene.normalized_max().y() + pinhole_->cy;
        rect_ = RectFromPixelBox(grid, std::min(u0, u1) - 1, std::max(u0, u1) + 1,
                                 std::min(v0, v1) - 1, std::max(v0, v1) + 1);
      } else {
        rect_ = full;
      }
    } else {
      rect_ = RectFromPixelBox(grid, scene.min().x() - 1, scene.max().x() + 1, scene.min().y() - 1,
                               scene.max().y() + 1);
      ortho_z_ = static_cast<float>(scene.min().z() - 1.0);
    }
    if (pinhole_ != nullptr && table_ == nullptr && !rect_.Empty()) {
      // An undistorted pinhole ray's x' depends on the column only and y' on the row only.
      column_dx_.resize(rect_.a1);
      row_dy_.resize(rect_.b1);
      for (int a = rect_.a0; a < rect_.a1; ++a) {
        column_dx_[a] = static_cast<float>((grid.U(a) - pinhole_->cx) / pinhole_->fx);
      }
      for (int b = rect_.b0; b < rect_.b1; ++b) {
        row_dy_[b] = static_cast<float>((grid.V(b) - pinhole_->cy) / pinhole_->fy);
      }
    }
  }

  const SampleRect& rect() const { return rect_; }
  RTCScene scene() const { return scene_; }

  // Embree reads a ray's origin, direction, tnear, time, mask and flags and writes only tfar and
  // the hit: the fields common to every ray are set once per thread, and a ray then costs its
  // direction (or orthographic origin), tfar and geomID (cast -2-3% on bench_ssme).
  void InitPackets(RTCRayHit16* packets, int count) const {
    for (int k = 0; k < count; ++k) {
      RTCRayHit16& p = packets[k];
      for (int j = 0; j < kLanes; ++j) {
        p.ray.org_x[j] = p.ray.org_y[j] = 0.0f;
        p.ray.org_z[j] = pinhole_ == nullptr ? ortho_z_ : 0.0f;
        p.ray.dir_x[j] = p.ray.dir_y[j] = 0.0f;
        p.ray.dir_z[j] = 1.0f;
        p.ray.tnear[j] = 0.0f;
        p.ray.tfar[j] = -std::numeric_limits<float>::infinity();  // inactive: tnear > tfar
        p.ray.time[j] = 0.0f;
        p.ray.mask[j] = 0xFFFFFFFFu;  // Debian's Embree is built with ray masks
        p.ray.id[j] = static_cast<unsigned>(k * kLanes + j);
        p.ray.flags[j] = 0;
        p.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
      }
    }
  }

  // How a sample's ray is made: kPinhole (x' from the column, y' from the row), kTable (the
  // undistorted direction table, with a box test), kOrtho (origin (u, v, zmin - 1)).
  enum class Kind { kPinhole, kTable, kOrtho };
  Kind kind() const {
    return pinhole_ == nullptr ? Kind::kOrtho : table_ != nullptr ? Kind::kTable : Kind::kPinhole;
  }

  // Writes the direction (orthographic: origin) of sample (a, b)'s ray into lane j of `p`; false
  // if the sample is a miss without a ray (a distorted pixel whose undistortion failed or that
  // lies outside the box).
  template <Kind K>
  bool Ray(int a, int b, size_t index, RTCRayHit16* p, int j) const {
    if constexpr (K == Kind::kOrtho) {
      p->ray.org_x[j] = static_cast<float>(grid_.U(a));
      p->ray.org_y[j] = static_cast<float>(grid_.V(b));
    } else if constexpr (K == Kind::kTable) {
      const Eigen::Vector2f& d = table_[index];
      // NaN (undistortion failed) fails both comparisons.
      const bool inside = use_normalized_box_ ? (d.x() >= nlo_.x() && d.x() <= nhi_.x() &&
                                                 d.y() >= nlo_.y() && d.y() <= nhi_.y())
                                              : (d.x() == d.x() && d.y() == d.y());
      if (!inside) return false;
      p->ray.dir_x[j] = d.x();
      p->ray.dir_y[j] = d.y();
    } else {
      p->ray.dir_x[j] = column_dx_[a];
      p->ray.dir_y[j] = row_dy_[b];
    }
    return true;
  }

 private:
  const SampleGrid& grid_;
  RTCScene scene_;
  SampleRect rect_;
  const PinholeCamera* pinhole_ = nullptr;
  const Eigen::Vector2f* table_ = nullptr;
  bool use_normalized_box_ = false;
  Eigen::Vector2f nlo_, nhi_;
  float ortho_z_ = 0.0f;
  std::vector<float> column_dx_, row_dy_;
};

// One thread's rays of one 8x8 tile, and the cast: four 16-ray SOA packets, sample (a, b) of the
// tile in lane (b - tb) * 8 + (a - ta) of the row-major sequence, cast as one coherent stream of
// packets (rtcIntersectNM). Samples without a ray stay in their lane, inactive (tnear > tfar), so
// a packet always holds two neighbouring rows of the tile. Against one rtcIntersect1M of the
// tile's rays, this skips Embree's AOS-to-SOA gather and scatter on every ray, and the
// prediction's packets stay square rather than compacted: Embree alone casts the engine's rays
// at ~119-130 M rays/s this way against ~93-104 M rays/s (bench_ssme --embree-only).
class TileStream {
 public:
  TileStream(const MeshRays& mesh, size_t cols) : mesh_(mesh), cols_(cols) {
    mesh.InitPackets(packets_, kPackets);
    rtcInitIntersectContext(&context_);
    context_.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  }

  // Queues the rays of the samples [ta, ea) x [tb, eb) of the tile with corner (ta, tb) whose
  // bit in `wanted` is set (bit 8 (b - tb) + (a - ta)); Cast writes the others, and those that
  // get no ray, as misses.
  void Fill(int ta, int tb, int ea, int eb, uint64_t wanted) {
    switch (mesh_.kind()) {
      case MeshRays::Kind::kPinhole:
        return FillAs<MeshRays::Kind::kPinhole>(ta, tb, ea, eb, wanted);
      case MeshRays::Kind::kTable:
        return FillAs<MeshRays::Kind::kTable>(ta, tb, ea, eb, wanted);
      case MeshRays::Kind::kOrtho:
        return FillAs<MeshRays::Kind::kOrtho>(ta, tb, ea, eb, wanted);
    }
  }

  // Casts the queued rays, writes the hits (or misses) of the tile's samples to the tile whose
  // first sample is `tile_out`, and returns as bits the samples that hit a triangle whose
  // `wanted` entry is non-zero (any triangle without `wanted`). `rays` counts the rays given to
  // Embree.
  uint64_t Cast(RayHit* tile_out, uint64_t* rays, const uint8_t* wanted = nullptr) {
    const uint64_t active = active_;
    if (active != 0) {
      const unsigned packets = static_cast<unsigned>((63 - std::countl_zero(active)) / kLanes + 1);
      rtcIntersectNM(mesh_.scene(), &context_, reinterpret_cast<RTCRayHitN*>(packets_), kLanes,
                     packets, sizeof(RTCRayHit16));
      *rays += static_cast<uint64_t>(std::popcount(active));
    }
    // A sample without a ray has an inactive lane, whose geomID Fill set to invalid and Embree
    // leaves alone: it reads as a miss.
    uint64_t hit_bits = 0;
    for (int y = 0; y < height_; ++y) {
      RayHit* out = tile_out + y * cols_;
      hit_bits |= width_ == kTile ? ReadRow<kTile>(y, kTile, wanted, out)
                                  : ReadRow<0>(y, width_, wanted, out);
    }
    active_ = 0;
    return hit_bits;
  }

 private:
  static constexpr int kPackets = kTile * kTile / kLanes;

  // Every lane of the tile gets its direction and is made active (tfar = inf) or inactive
  // (tfar = -inf < tnear) with an invalid geomID, with no branch per sample. The lanes outside a
  // clipped tile are made inactive too, or a lane Embree cast for an earlier tile would be cast
  // again.
  template <MeshRays::Kind K>
  void FillAs(int ta, int tb, int ea, int eb, uint64_t wanted) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    width_ = ea - ta;
    height_ = eb - tb;
    if (width_ < kTile || height_ < kTile) {
      for (RTCRayHit16& p : packets_)
        std::fill(std::begin(p.ray.tfar), std::end(p.ray.tfar), -kInf);
    }
    uint64_t active = 0;
    for (int y = 0; y < height_; ++y) {
      active |= width_ == kTile ? FillRow<K, kTile>(ta, tb, y, kTile, wanted)
                                : FillRow<K, 0>(ta, tb, y, width_, wanted);
    }
    active_ = active;
  }

  // Row y of the tile, `width` samples (W if non-zero: a full row, whose loops the compiler
  // unrolls and vectorizes); returns the row's active bits.
  template <MeshRays::Kind K, int W>
  uint64_t FillRow(int ta, int tb, int y, int width, uint64_t wanted) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    const int w = W != 0 ? W : width;
    const size_t index = static_cast<size_t>(tb + y) * cols_ + ta;
    RTCRayHit16& p = packets_[y * kTile / kLanes];
    const int j0 = y * kTile % kLanes;
    uint64_t active = 0;
    for (int x = 0; x < w; ++x) {
      const int slot = y * kTile + x;
      const bool ray =
          mesh_.Ray<K>(ta + x, tb + y, index + x, &p, j0 + x) && ((wanted >> slot) & 1);
      p.ray.tfar[j0 + x] = ray ? kInf : -kInf;
      p.hit.geomID[j0 + x] = RTC_INVALID_GEOMETRY_ID;
      active |= uint64_t{ray} << slot;
    }
    return active;
  }

  template <int W>
  uint64_t ReadRow(int y, int width, const uint8_t* wanted, RayHit* out) const {
    const int w = W != 0 ? W : width;
    const RTCRayHit16& p = packets_[y * kTile / kLanes];
    const int j0 = y * kTile % kLanes;
    uint64_t bits = 0;
    for (int x = 0; x < w; ++x) {
      const int j = j0 + x;
      const bool hit = p.hit.geomID[j] != RTC_INVALID_GEOMETRY_ID;
      out[x].prim = hit ? p.hit.primID[j] : kNoHit;
      out[x].u = hit ? p.hit.u[j] : 0.0f;
      out[x].v = hit ? p.hit.v[j] : 0.0f;
      const bool keep = hit && (wanted == nullptr || wanted[p.hit.primID[j]] != 0);
      bits |= uint64_t{keep} << (y * kTile + x);
    }
    return bits;
  }

  const MeshRays& mesh_;
  size_t cols_;
  RTCIntersectContext context_;
  RTCRayHit16 packets_[kPackets];  // RTC_ALIGN(64)
  uint64_t active_ = 0;            // the slots with a queued ray
  int width_ = 0, height_ = 0;     // the queued tile's extent
};

// Calls row(*state, tb, eb, rays) for the rows of 8x8 tiles [tb, eb) of `rect` (from its corner;
// the last one clipped), OpenMP over rows of tiles, FTZ/DAZ on; `state` is made once per thread by
// make_state(), and the row adds its rays to rays[0] (GT or the only mesh) and rays[1]
// (prediction), which are returned summed over the threads.
//
// One work item per row of tiles: the threads then write disjoint rows of `hits`, never
// neighbouring pixels of one cache line (items of 4 tiles made the 2-thread cast 1.5x).
template <typename MakeState, typename RowFn>
std::array<uint64_t, 2> ForEachTileRow(const SampleRect& rect, int num_threads,
                                       MakeState make_state, RowFn row) {
  uint64_t rays[2] = {0, 0};
  const int tiles_y = (rect.b1 - rect.b0 + kTile - 1) / kTile;
#pragma omp parallel num_threads(Threads(num_threads)) reduction(+ : rays[:2])
  {
    ScopedFtzDaz ftz;
    auto state = make_state();
#pragma omp for schedule(dynamic, 1)
    for (int tile_row = 0; tile_row < tiles_y; ++tile_row) {
      const int tb = rect.b0 + tile_row * kTile;
      row(*state, tb, std::min(tb + kTile, rect.b1), rays);
    }
  }
  return {rays[0], rays[1]};
}

}  // namespace raycast_internal
using raycast_internal::ForEachTileRow;
using raycast_internal::MeshRays;
using raycast_internal::TileStream;

CastStats CastRays(const ViewScene& scene, const Camera& camera, const SampleGrid& grid,
                   RayTable* ray_table, int num_threads, std::vector<RayHit>* hits) {
  CastStats stats;
  if (hits->size() != grid.Size()) throw std::invalid_argument("CastRays: hits has wrong size");
  const MeshRays mesh(scene, camera, grid, ray_table, num_threads);
  stats.rect = mesh.rect();
  if (stats.rect.Empty()) return stats;
  RayHit* out = hits->data();
  const SampleRect& rect = stats.rect;
  stats.rays = ForEachTileRow(
      rect, num_threads, [&] { return std::make_unique<TileStream>(mesh, grid.cols); },
      [&](TileStream& stream, int tb, int eb, uint64_t* rays) {
        for (int ta = rect.a0; ta < rect.a1; ta += kTile) {
          RayHit* tile_out = out + grid.Index(ta, tb);
          stream.Fill(ta, tb, std::min(ta + kTile, rect.a1), eb, ~uint64_t{0});
          stream.Cast(tile_out, rays);
        }
      })[0];
  return stats;
}

class PairCast::Streams {
 public:
  explicit Streams(const Impl& impl);
  TileStream gt;
  std::vector<std::unique_ptr<TileStream>> preds;  // [m], nullptr where pred_rect(m) is empty
};

struct PairCast::Impl {
  Impl(const CastTarget& gt, const std::vector<CastTarget>& preds, const SampleGrid& grid,
       int num_threads, const uint8_t* wanted)
      : grid(grid),
        gt_mesh(*gt.scene, *gt.camera, grid, gt.ray_table, num_threads),
        gt_triangles_wanted(wanted),
        pred_meshes(preds.size()),
        pred_rects(preds.size()) {
    gt_rect = gt_mesh.rect();
    if (gt_rect.Empty()) return;
    for (size_t m = 0; m < preds.size(); ++m) {
      const CastTarget& pred = preds[m];
      if (pred.scene == nullptr) continue;
      pred_meshes[m].emplace(*pred.scene, *pred.camera, grid, pred.ray_table, num_threads);
      SampleRect pr = pred_meshes[m]->rect();
      pr.a0 = std::max(pr.a0, gt_rect.a0);
      pr.a1 = std::min(pr.a1, gt_rect.a1);
      pr.b0 = std::max(pr.b0, gt_rect.b0);
      pr.b1 = std::min(pr.b1, gt_rect.b1);
      if (!pr.Empty()) pred_rects[m] = pr;
    }
  }

  const SampleGrid& grid;
  MeshRays gt_mesh;
  const uint8_t* gt_triangles_wanted;
  std::vector<std::optional<MeshRays>> pred_meshes;
  SampleRect gt_rect;
  std::vector<SampleRect> pred_rects;  // empty: no predicted rays
};

PairCast::Streams::Streams(const Impl& impl) : gt(impl.gt_mesh, impl.grid.cols) {
  preds.resize(impl.pred_rects.size());
  for (size_t m = 0; m < preds.size(); ++m) {
    if (!impl.pred_rects[m].Empty()) {
      preds[m] = std::make_unique<TileStream>(*impl.pred_meshes[m], impl.grid.cols);
    }
  }
}

PairCast::PairCast(const CastTarget& gt, const CastTarget& pred, const SampleGrid& grid,
                   int num_threads, const uint8_t* gt_triangles_wanted)
    : PairCast(gt, std::vector<CastTarget>{pred}, grid, num_threads, gt_triangles_wanted) {}
PairCast::PairCast(const CastTarget& gt, const std::vector<CastTarget>& preds,
                   const SampleGrid& grid, int num_threads, const uint8_t* gt_triangles_wanted)
    : impl_(std::make_unique<Impl>(gt, preds, grid, num_threads, gt_triangles_wanted)) {}
PairCast::~PairCast() = default;
size_t PairCast::num_predictions() const { return impl_->pred_rects.size(); }
const SampleRect& PairCast::gt_rect() const { return impl_->gt_rect; }
const SampleRect& PairCast::pred_rect(size_t m) const { return impl_->pred_rects.at(m); }
PairCast::StreamsPtr PairCast::NewStreams() const { return StreamsPtr(new Streams(*impl_)); }
void PairCast::StreamsDeleter::operator()(Streams* streams) const { delete streams; }

void PairCast::CastRows(int row0, int row1, Streams* s, RayHit* gt_rows, RayHit* pred_rows,
                        uint64_t rays[2]) const {
  CastRows(row0, row1, s, gt_rows, &pred_rows, rays);
}

void PairCast::CastRows(int row0, int row1, Streams* s, RayHit* gt_rows, RayHit* const* pred_rows,
                        uint64_t* rays) const {
  const Impl& m = *impl_;
  const SampleRect& gr = m.gt_rect;
  const size_t cols = m.grid.cols;
  auto at = [cols, row0](RayHit* rows, int a, int b) {
    return rows + static_cast<size_t>(b - row0) * cols + a;
  };
  const int b0 = std::max(row0, gr.b0), b1 = std::min(row1, gr.b1);
  if (b0 >= b1) return;
  ScopedFtzDaz ftz;
  for (int tb = b0; tb < b1; tb += kTile) {
    const int eb = std::min(tb + kTile, b1);
    for (int ta = gr.a0; ta < gr.a1; ta += kTile) {
      const int ea = std::min(ta + kTile, gr.a1);
      RayHit* gt_tile = at(gt_rows, ta, tb);
      s->gt.Fill(ta, tb, ea, eb, ~uint64_t{0});
      const uint64_t gt_hit = s->gt.Cast(gt_tile, &rays[0], m.gt_triangles_wanted);
      for (size_t p = 0; p < s->preds.size(); ++p) {
        if (!s->preds[p]) continue;
        // The prediction's rays only where the GT hit (protocol 2.1 compares flows there only),
        // in the part of the tile inside the prediction's rect.
        const SampleRect& pr = m.pred_rects[p];
        const int pa0 = std::max(ta, pr.a0), pa1 = std::min(ea, pr.a1);
        const int pb0 = std::max(tb, pr.b0), pb1 = std::min(eb, pr.b1);
        if (pa0 >= pa1 || pb0 >= pb1) continue;
        // Bits of the tile's samples, relative to (ta, tb), shifted to the clipped corner.
        const int shift = (pb0 - tb) * kTile + (pa0 - ta);
        RayHit* pred_tile = at(pred_rows[p], pa0, pb0);
        s->preds[p]->Fill(pa0, pb0, pa1, pb1, gt_hit >> shift);
        s->preds[p]->Cast(pred_tile, &rays[1 + p]);
      }
    }
  }
}

PairCastStats CastGtAndPrediction(const CastTarget& gt, const CastTarget& pred,
                                  const SampleGrid& grid, int num_threads,
                                  const uint8_t* gt_triangles_wanted) {
  if (gt.hits->size() != grid.Size() ||
      (pred.scene != nullptr && pred.hits->size() != grid.Size())) {
    throw std::invalid_argument("CastGtAndPrediction: hits have the wrong size");
  }
  const PairCast cast(gt, pred, grid, num_threads, gt_triangles_wanted);
  PairCastStats stats;
  stats.gt.rect = cast.gt_rect();
  stats.pred.rect = cast.pred_rect();
  const SampleRect& rect = stats.gt.rect;
  if (rect.Empty()) return stats;
  RayHit* gt_out = gt.hits->data();
  RayHit* pred_out = stats.pred.rect.Empty() ? nullptr : pred.hits->data();
  const std::array<uint64_t, 2> rays = ForEachTileRow(
      rect, num_threads, [&] { return cast.NewStreams(); },
      [&](PairCast::Streams& streams, int tb, int eb, uint64_t* row_rays) {
        const size_t offset = grid.Index(0, tb);
        cast.CastRows(tb, eb, &streams, gt_out + offset,
                      pred_out != nullptr ? pred_out + offset : nullptr, row_rays);
      });
  stats.gt.rays = rays[0];
  stats.pred.rays = rays[1];
  return stats;
}

}  // namespace ssme

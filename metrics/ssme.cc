#include "metrics/ssme.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "metrics/raycast.h"

namespace ssme {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Rows of the sample grid per reduction block. Blocks are fixed by the grid, not by the threads,
// and their partial sums are reduced in block order: results do not depend on the thread count.
constexpr int kBlockRows = 8;

// Windows are carried in chunks of kLanes frames (one AVX-512 register of doubles): the ring
// stores kLanes extra slots so a chunk never needs a scalar tail; lanes past the last window
// are masked by their zero "present" weight.
constexpr int kLanes = 8;
inline int PaddedWindows(int hmax) { return (hmax + kLanes) / kLanes * kLanes; }  // > hmax
// Rings hold at least kFixedSlots slots, so for N_H <= 31 the per-coordinate stride is the
// compile-time kFixedStride: the fused kernel then addresses the y and z rows of a vertex by
// constant offsets from one pointer instead of keeping nine pointers per mesh in registers.
constexpr int kFixedSlots = 32;
constexpr int kFixedStride = 2 * kFixedSlots + kLanes;

enum class ProjKind : uint8_t { kPinhole, kPinholeDistorted, kOrtho, kMixed };

// The last N_H + 1 frames of one mesh, in view space (double, for carrying; homogeneous pixel
// coordinates for undistorted pinhole frames) and as float view vertices (for the Embree scene of
// the frame being evaluated). Positions are stored vertex-major
// over a doubled ring: frame f sits in slots f % S and f % S + S (and f % S + 2S while that is
// below the padded stride 2S + kLanes), so the frames t..t+N_H of one vertex, and the padding of
// their last chunk, are contiguous from slot t % S on (pixel-major carrying reads them in one
// sweep).
class MeshRing {
 public:
  MeshRing(const FrameSource& source, int num_slots, std::string what)
      : source_(source),
        what_(std::move(what)),
        slots_(num_slots),
        stride_(2 * num_slots + kLanes) {
    const auto& triangles = source.Triangles();
    for (const Triangle& tri : triangles) {
      for (uint32_t i : tri) max_index_ = std::max<int64_t>(max_index_, i);
    }
    present_.assign(stride_, 0);
    kind_.assign(stride_, ProjKind::kPinhole);
    fx_.assign(stride_, 1);
    fy_.assign(stride_, 1);
    cx_.assign(stride_, 0);
    cy_.assign(stride_, 0);
    dist_.assign(stride_ * 8, 0);
    cameras_.resize(slots_);
    view_float_.resize(slots_);
    zmin_.assign(stride_, 0);
    zmax_.assign(stride_, 0);
  }

  size_t num_vertices() const { return num_vertices_; }
  int stride() const { return stride_; }

  // Loads frame t into its slot (or marks the slot empty for a missing frame).
  void Load(size_t t) {
    const int slot = static_cast<int>(t % slots_);
    if (!source_.HasFrame(t)) {
      for (int s = slot; s < stride_; s += slots_) present_[s] = 0;
      return;
    }
    MeshFrame frame = source_.LoadFrame(t);
    const std::string name = source_.FrameName(t);
    if (frame.vertices.empty()) {
      throw InputError(fmt::format("{} frame {}: mesh has no vertices", what_, name));
    }
    if (static_cast<int64_t>(frame.vertices.size()) <= max_index_) {
      throw InputError(fmt::format("{} frame {}: {} vertices but the triangles reference vertex {}",
                                   what_, name, frame.vertices.size(), max_index_));
    }
    if (num_vertices_ == 0) {
      num_vertices_ = frame.vertices.size();
      positions_.assign(num_vertices_ * 3 * stride_, 0.0);
    } else if (frame.vertices.size() != num_vertices_) {
      throw InputError(fmt::format("{} frame {}: {} vertices, but earlier frames have {}", what_,
                                   name, frame.vertices.size(), num_vertices_));
    }
    SetCamera(slot, frame.camera, name);
    // An undistorted pinhole frame is carried in homogeneous pixel coordinates
    // (fx x + cx z, fy y + cy z, z): its projection is then one division per coordinate pair.
    const bool homogeneous = kind_[slot] == ProjKind::kPinhole;
    const double fx = fx_[slot], fy = fy_[slot], cx = cx_[slot], cy = cy_[slot];
    std::vector<Eigen::Vector3f>& view = view_float_[slot];
    view.resize(num_vertices_);
    const int stride = stride_;
    double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
    for (size_t i = 0; i < num_vertices_; ++i) {
      const Eigen::Vector3f& x = frame.vertices[i];
      if (!x.allFinite()) {
        throw InputError(fmt::format("{} frame {}: vertex {} is not finite", what_, name, i));
      }
      const Eigen::Vector3d v = ToView(frame.camera, x.cast<double>());
      if (!v.allFinite()) {
        throw InputError(
            fmt::format("{} frame {}: vertex {} is not finite in view space", what_, name, i));
      }
      view[i] = v.cast<float>();
      zmin = std::min(zmin, v.z());
      zmax = std::max(zmax, v.z());
      const Eigen::Vector3d carried =
          homogeneous ? Eigen::Vector3d(fx * v.x() + cx * v.z(), fy * v.y() + cy * v.z(), v.z())
                      : v;
      double* p = &positions_[i * 3 * stride];
      for (int c = 0; c < 3; ++c) {
        for (int s = slot; s < stride; s += slots_) p[c * stride + s] = carried[c];
      }
    }
    for (int s = slot; s < stride_; s += slots_) {
      present_[s] = 1;
      zmin_[s] = zmin;
      zmax_[s] = zmax;
    }
  }

  // Whether every vertex of the present slots among [base, base + n) has view depth
  // z >= zmin > 1e-3 zmax > 0, or the slot is orthographic. Then every point carried with
  // Embree's weights (u, v >= 0, u + v <= 1 up to float rounding) has z > 0, by a margin far
  // above the rounding of the edge form, and Project's ok is 1. Slots without a frame (past the
  // end of a short sequence, missing predicted frames) are read too, but their lanes have weight
  // present = 0 on both kernel paths, whatever ok is.
  bool InFront(int base, int n) const {
    for (int s = base; s < base + n; ++s) {
      if (present_[s] == 0 || kind_[s] == ProjKind::kOrtho) continue;
      if (!(zmin_[s] > 0 && zmin_[s] > 1e-3 * zmax_[s])) return false;
    }
    return true;
  }

  bool Present(size_t t) const { return present_[t % slots_] != 0; }
  const Camera& camera(size_t t) const { return cameras_[t % slots_]; }
  const std::vector<Eigen::Vector3f>& view_float(size_t t) const { return view_float_[t % slots_]; }

  // Projection kind shared by the present frames of slots [base, base + n], or kMixed.
  ProjKind WindowKind(int base, int n) const {
    ProjKind kind = ProjKind::kMixed;
    bool first = true;
    for (int i = base; i <= base + n; ++i) {
      if (!present_[i]) continue;
      if (first) {
        kind = kind_[i];
        first = false;
      } else if (kind_[i] != kind) {
        return ProjKind::kMixed;
      }
    }
    return first ? ProjKind::kPinhole : kind;
  }

  const double* positions(uint32_t vertex) const {
    return &positions_[static_cast<size_t>(vertex) * 3 * stride_];
  }
  const uint8_t* present() const { return present_.data(); }
  const double* fx() const { return fx_.data(); }
  const double* fy() const { return fy_.data(); }
  const double* cx() const { return cx_.data(); }
  const double* cy() const { return cy_.data(); }
  const double* dist(int coefficient) const { return &dist_[coefficient * stride_]; }
  const ProjKind* kinds() const { return kind_.data(); }

 private:
  void SetCamera(int slot, const Camera& camera, const std::string& name) {
    cameras_[slot] = camera;
    ProjKind kind = ProjKind::kOrtho;
    double fx = 1, fy = 1, cx = 0, cy = 0;
    std::array<double, 8> dist{};
    if (const auto* pinhole = std::get_if<PinholeCamera>(&camera)) {
      fx = pinhole->fx;
      fy = pinhole->fy;
      cx = pinhole->cx;
      cy = pinhole->cy;
      dist = pinhole->distortion.coeffs;
      bool finite = std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) &&
                    std::isfinite(cy) && fx != 0 && fy != 0 &&
                    pinhole->cam_from_world.rotation.allFinite() &&
                    pinhole->cam_from_world.translation.allFinite();
      for (double c : dist) finite = finite && std::isfinite(c);
      if (!finite) {
        throw InputError(
            fmt::format("{} frame {}: invalid pinhole camera (non-finite values or "
                        "zero focal length)",
                        what_, name));
      }
      kind = pinhole->distortion.IsZero() ? ProjKind::kPinhole : ProjKind::kPinholeDistorted;
    } else {
      const auto& ortho = std::get<OrthographicCamera>(camera);
      if (!ortho.A.allFinite() || !ortho.b.allFinite() || ortho.A.determinant() == 0) {
        throw InputError(fmt::format(
            "{} frame {}: invalid orthographic camera (non-finite or singular)", what_, name));
      }
    }
    for (int s = slot; s < stride_; s += slots_) {
      kind_[s] = kind;
      fx_[s] = fx;
      fy_[s] = fy;
      cx_[s] = cx;
      cy_[s] = cy;
      for (int c = 0; c < 8; ++c) dist_[c * stride_ + s] = dist[c];
    }
  }

  const FrameSource& source_;
  const std::string what_;  // "GT" or the prediction's label, for messages
  const int slots_;
  const int stride_;  // per coordinate: 2 * slots_ + kLanes
  int64_t max_index_ = -1;
  size_t num_vertices_ = 0;
  std::vector<double> positions_;  // [vertex][coordinate][stride_]
  std::vector<uint8_t> present_;
  std::vector<ProjKind> kind_;
  std::vector<double> fx_, fy_, cx_, cy_;
  std::vector<double> dist_;         // [coefficient][stride_]
  std::vector<double> zmin_, zmax_;  // [stride_]: view depth range of the slot's vertices
  std::vector<Camera> cameras_;
  std::vector<std::vector<Eigen::Vector3f>> view_float_;
};

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__) && \
    !defined(SSME_NO_KERNEL_CLONES)
// The per-pixel kernel is compiled for x86-64-v4 (AVX-512, 8 doubles), x86-64-v3 (AVX2 + FMA, 4)
// and baseline x86-64 (SSE2, 2), chosen at run time: the binary stays portable (no
// -march=native). The multiply-adds are explicit (Fma below) and the compiler fuses no others
// (-ffp-contract=off, metrics/CMakeLists.txt): the v3 and v4 clones run them as FMA instructions,
// the baseline one calls libm's fma, which rounds the same way (IEEE 754 fusedMultiplyAdd). Every
// result is the same on all paths; a CPU without FMA (before ~2013) runs the stage slower.
#define SSME_KERNEL_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define SSME_KERNEL_CLONES
#endif
#define SSME_ALWAYS_INLINE inline __attribute__((always_inline))
#define SSME_ALWAYS_INLINE_LAMBDA __attribute__((always_inline))

// err[h] = |f_{t:t+h} - f'_{t:t+h}|_2 and valid[h] = 1 where both carried points project at t
// and t + h and present[h] = 1 (the predicted frame t + h is present, h in 1..hmax); err = 0,
// valid = 0 elsewhere (h = 0..npad-1; present[0] = 0 and present[h > hmax] = 0).
SSME_ALWAYS_INLINE void CompareFlows(int npad, const double* __restrict gu,
                                     const double* __restrict gv, const double* __restrict gok,
                                     const double* __restrict pu, const double* __restrict pv,
                                     const double* __restrict pok, const double* __restrict present,
                                     double* __restrict err, double* __restrict valid) {
  // f' - f = (x'_h - x_h) - (x'_0 - x_0): one subtraction fewer per window than
  // (x'_h - x'_0) - (x_h - x_0), the same up to rounding.
  const double du0 = pu[0] - gu[0], dv0 = pv[0] - gv[0];
  const double ok0 = gok[0] * pok[0];
  for (int h = 0; h < npad; ++h) {
    const double ex = (pu[h] - gu[h]) - du0;
    const double ey = (pv[h] - gv[h]) - dv0;
    const double v = ok0 * gok[h] * pok[h] * present[h];
    const double e = std::sqrt(std::fma(ex, ex, ey * ey));  // vectorizes: see CMakeLists.txt
    err[h] = v != 0 ? e : 0.0;
    valid[h] = v;
  }
}

// kLanes doubles: one chunk of windows. Written with GCC vector types, so each clone of
// ProcessBlock gets its own width.
typedef double Lanes __attribute__((vector_size(kLanes * sizeof(double))));

SSME_ALWAYS_INLINE Lanes LoadLanes(const double* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
SSME_ALWAYS_INLINE void StoreLanes(double* p, Lanes v) { std::memcpy(p, &v, sizeof v); }
// 0 + x, not an initializer list: GCC schedules the loop around it better (the list form ran the
// stage 10% slower). It turns a weight of -0 into +0, which changes no result: a zero weight's
// term only decides the sign of an exact zero, and signs of zeros vanish in |f - f'|.
SSME_ALWAYS_INLINE Lanes Splat(double x) { return Lanes{} + x; }
SSME_ALWAYS_INLINE Lanes Select(Lanes mask_source, Lanes a, Lanes b) {  // a where != 0
  return mask_source != 0 ? a : b;
}
SSME_ALWAYS_INLINE Lanes Sqrt(Lanes x) {
  Lanes r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(x[l]);  // one vector sqrt (SLP)
  return r;
}

// a * b + c, rounded once, lane by lane: one vfmadd in the v3/v4 clones. Fusing the carry's
// barycentric sums and |f - f'|^2 ran the stage ~7% faster on bench_ssme (AVX-512).
SSME_ALWAYS_INLINE Lanes Fma(Lanes a, Lanes b, Lanes c) {
  Lanes r;
#pragma GCC unroll 1
  for (int l = 0; l < kLanes; ++l) r[l] = __builtin_fma(a[l], b[l], c[l]);
  return r;
}

// FrameWork::tri_regions of a GT triangle whose vertices have different region masks (masks use
// bits 0..31).
constexpr uint64_t kMixedRegions = uint64_t{1} << 32;

// One hit's carried point over one chunk of kLanes windows (slots base + chunk ...), projected by
// a frame of kind K, for both passes. The point is X(h) = sum_k b_k V_{t+h}[tri_k], formed as
// V_0 + u (V_1 - V_0) + v (V_2 - V_0) with Embree's (u, v) (2 multiplications per coordinate
// instead of 3; equal up to rounding). Undistorted pinhole frames are stored in homogeneous pixel
// coordinates (MeshRing), so their projection is u = x (1/z), v = y (1/z): it commutes with the
// barycentric sum because it is linear before the division.
template <ProjKind K>
struct ChunkData {
  Lanes x[3][3];  // [0][c]: vertex 0; [1][c], [2][c]: the edges from it to vertices 1 and 2
  Lanes k1, k2, p1, p2, k3, k4, k5, k6, fx, fy, cx, cy;
  SSME_ALWAYS_INLINE void Load(const MeshRing& ring, const Triangle& tri, int base, int chunk,
                               int stride) {
    for (int k = 0; k < 3; ++k) {
      const double* p = ring.positions(tri[k]) + base + chunk;
      for (int c = 0; c < 3; ++c) x[k][c] = LoadLanes(p + c * stride);
    }
    for (int c = 0; c < 3; ++c) {  // the edges
      x[1][c] = x[1][c] - x[0][c];
      x[2][c] = x[2][c] - x[0][c];
    }
    if constexpr (K == ProjKind::kPinholeDistorted) {
      const int s = base + chunk;
      k1 = LoadLanes(ring.dist(0) + s), k2 = LoadLanes(ring.dist(1) + s);
      p1 = LoadLanes(ring.dist(2) + s), p2 = LoadLanes(ring.dist(3) + s);
      k3 = LoadLanes(ring.dist(4) + s), k4 = LoadLanes(ring.dist(5) + s);
      k5 = LoadLanes(ring.dist(6) + s), k6 = LoadLanes(ring.dist(7) + s);
      fx = LoadLanes(ring.fx() + s), fy = LoadLanes(ring.fy() + s);
      cx = LoadLanes(ring.cx() + s), cy = LoadLanes(ring.cy() + s);
    }
  }
  // The projection of the point with Embree weights (b1, b2) = (u, v) in every window of the
  // chunk: ok = 1 where it has one, else 0 (then u, v are meaningless, maybe inf or NaN).
  SSME_ALWAYS_INLINE void Project(double b1, double b2, Lanes* u, Lanes* v, Lanes* ok) const {
    const Lanes w1 = Splat(b1), w2 = Splat(b2);
    if constexpr (K == ProjKind::kOrtho) {
      *u = Fma(w2, x[2][0], Fma(w1, x[1][0], x[0][0]));
      *v = Fma(w2, x[2][1], Fma(w1, x[1][1], x[0][1]));
      *ok = Splat(1.0);
    } else {
      const Lanes xc = Fma(w2, x[2][0], Fma(w1, x[1][0], x[0][0]));
      const Lanes yc = Fma(w2, x[2][1], Fma(w1, x[1][1], x[0][1]));
      const Lanes z = Fma(w2, x[2][2], Fma(w1, x[1][2], x[0][2]));
      const Lanes inv = 1.0 / z;
      *ok = z > 0 ? Splat(1.0) : Splat(0.0);
      if constexpr (K == ProjKind::kPinhole) {
        *u = xc * inv;
        *v = yc * inv;
      } else {
        const Lanes xn = xc * inv, yn = yc * inv;
        const Lanes r2 = xn * xn + yn * yn, r4 = r2 * r2, r6 = r4 * r2;
        const Lanes radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
        const Lanes xd = xn * radial + 2 * p1 * xn * yn + p2 * (r2 + 2 * xn * xn);
        const Lanes yd = yn * radial + p1 * (r2 + 2 * yn * yn) + 2 * p2 * xn * yn;
        *u = fx * xd + cx;
        *v = fy * yd + cy;
      }
    }
  }
};

// x_h and ok[h] of one hit for h = 0..npad-1 (npad a multiple of kLanes) into arrays: the general
// pass (error maps; windows whose frames have different camera kinds, projected slot by slot).
template <ProjKind K>
SSME_ALWAYS_INLINE void ProjectChunk(const MeshRing& ring, const Triangle& tri, const RayHit& hit,
                                     int base, int chunk, Lanes* u, Lanes* v, Lanes* ok) {
  ChunkData<K> d;
  d.Load(ring, tri, base, chunk, ring.stride());
  d.Project(hit.u, hit.v, u, v, ok);
}

SSME_ALWAYS_INLINE void CarryAndProject(const MeshRing& ring, const Triangle& tri,
                                        const RayHit& hit, int base, int npad, ProjKind kind,
                                        double* __restrict us, double* __restrict vs,
                                        double* __restrict ok) {
  for (int chunk = 0; chunk < npad; chunk += kLanes) {
    Lanes u{}, v{}, o{};  // {}: every lane is set below, which GCC cannot see for kMixed
    switch (kind) {
      case ProjKind::kPinhole:
        ProjectChunk<ProjKind::kPinhole>(ring, tri, hit, base, chunk, &u, &v, &o);
        break;
      case ProjKind::kPinholeDistorted:
        ProjectChunk<ProjKind::kPinholeDistorted>(ring, tri, hit, base, chunk, &u, &v, &o);
        break;
      case ProjKind::kOrtho:
        ProjectChunk<ProjKind::kOrtho>(ring, tri, hit, base, chunk, &u, &v, &o);
        break;
      default: {  // each lane as its slot's kind projects it; missing slots are masked
        Lanes uk[3], vk[3], ok_k[3];
        ProjectChunk<ProjKind::kPinhole>(ring, tri, hit, base, chunk, &uk[0], &vk[0], &ok_k[0]);
        ProjectChunk<ProjKind::kPinholeDistorted>(ring, tri, hit, base, chunk, &uk[1], &vk[1],
                                                  &ok_k[1]);
        ProjectChunk<ProjKind::kOrtho>(ring, tri, hit, base, chunk, &uk[2], &vk[2], &ok_k[2]);
        for (int l = 0; l < kLanes; ++l) {
          const int s = base + chunk + l;
          const ProjKind k = ring.kinds()[s];
          const int i = k == ProjKind::kPinhole ? 0 : k == ProjKind::kOrtho ? 2 : 1;
          const bool use = ring.present()[s] != 0 && ok_k[i][l] != 0;
          o[l] = use ? ok_k[i][l] : 0.0;
          u[l] = use ? uk[i][l] : 0.0;
          v[l] = use ? vk[i][l] : 0.0;
        }
      }
    }
    StoreLanes(us + chunk, u);
    StoreLanes(vs + chunk, v);
    StoreLanes(ok + chunk, o);
  }
}

// Per block of kBlockRows sample rows and per prediction: sums of |f - f'| and counts per
// (region, h), and the coverage counts per region. Within the block, windows are first summed per
// distinct region mask (a pixel adds its N_H values once, not once per region), then spread to
// the regions.
struct BlockPartial {
  std::vector<double> sum;      // [region * N_H + h - 1]
  std::vector<uint64_t> count;  // same
  std::vector<uint64_t> gt, both;
  uint64_t pixel_windows = 0;
  void Reset() {
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0);
    std::fill(gt.begin(), gt.end(), 0);
    std::fill(both.begin(), both.end(), 0);
    pixel_windows = 0;
  }
};

// Pixels per segment of a block: the GT's carried points of a segment's pixels are computed once
// into ThreadScratch::gt_carry, then each prediction carries its own hits of those pixels and
// compares them against these. 64 pixels of 32 windows are 32 KiB of u, v: the buffer stays in
// the L1 cache while every prediction reads it.
constexpr int kSegment = 64;

// One prediction's share of a thread's scratch (ThreadScratch::preds): its per-mask sums and
// both-hit counts. Aligned to cache lines: the counts change on every pixel.
struct alignas(64) PredictionScratch {
  std::vector<uint64_t> mask_both;           // [mask slot]
  std::vector<double> mask_sum, mask_count;  // [mask slot * PaddedWindows(N_H) + h]
};

// Per thread. The per-mask sums and coverage counts live here, not in the block's BlockPartial:
// the blocks' small arrays share cache lines, and the threads work on neighbouring blocks, so
// counting in place was false sharing on every pixel (2-thread speed-up of the stage 1.34x).
// One per thread for the whole sequence, side by side in a vector: aligned to cache lines, so the
// threads' vector headers (changed by push_back and resize) never share one.
struct alignas(64) ThreadScratch {
  // n: PaddedWindows(N_H); block_samples: the samples of one block of rows; M predictions.
  ThreadScratch(int n, size_t block_samples, size_t num_predictions)
      : pu(n),
        pv(n),
        pok(n),
        err(n),
        valid(n),
        gt_rows(block_samples),
        pred_rows(num_predictions, std::vector<RayHit>(block_samples)),
        rays(1 + num_predictions),
        preds(num_predictions),
        gt_carry_storage(static_cast<size_t>(kSegment) * 3 * n + kLanes) {}

  // The segment's x'_{t+h}: pixel i's u, v (and ok) at gt_carry() + i * FrameWork::carry_stride
  // + {0, npad, 2 npad} + h. 64-byte aligned, so every chunk of windows is one aligned load.
  double* gt_carry() {
    const auto address = reinterpret_cast<uintptr_t>(gt_carry_storage.data());
    const uintptr_t aligned = (address + 63) & ~uintptr_t{63};
    return gt_carry_storage.data() + (aligned - address) / sizeof(double);
  }

  std::vector<double> pu, pv, pok, err, valid;  // one pixel of the general pass
  std::vector<RayHit> gt_rows;                  // the block's hits (ProcessBlock)
  std::vector<std::vector<RayHit>> pred_rows;   // [m]: likewise, prediction m's
  std::vector<uint64_t> rays;                   // [0]: GT, [1 + m]: prediction m
  // The block's distinct region masks in the order seen, and the GT-hit counts of each: the same
  // for every prediction, as the masks are the GT's (protocol 2.4).
  std::vector<uint32_t> masks;
  std::vector<uint64_t> mask_gt;
  std::vector<PredictionScratch> preds;  // [m]
  // The segment: pixels of the block hit by the GT and by some prediction, in a region or in an
  // error map, in pixel order: their GT hits, mask slots, columns and places in the block's rows.
  int seg_n = 0;
  std::array<RayHit, kSegment> seg_gt;
  std::array<int, kSegment> seg_slot, seg_a, seg_b;
  std::array<uint32_t, kSegment> seg_in_block;
  std::array<RayHit, kSegment> seg_pred;  // one prediction's hits at the segment's pixels
  std::vector<double> gt_carry_storage;
};

// What a block needs about one prediction at frame t.
struct PredictionWork {
  const MeshRing* ring;
  const Triangle* tris;
  bool present;     // the predicted frame t is present
  SampleRect rect;  // PairCast::pred_rect: where the prediction's hits are
  ProjKind kind;
  bool in_front;  // MeshRing::InFront for the GT and this prediction over the slots read
  bool fused;     // no error map and one camera kind over the window: the fused pass
  // [h], h < npad: 1 if the predicted frame t + h is present and 1 <= h <= hmax, else 0.
  const double* present_h;
  ErrorMap* map;
  int flow_h;
};

// Everything a block needs about frame t.
struct FrameWork {
  const SampleGrid* grid;
  SampleRect gt_rect;
  const Triangle* gt_tris;
  const MeshRing* gt_ring;
  ProjKind gt_kind;
  bool fixed_stride;  // every ring's stride is kFixedStride
  bool carry_ok;      // gt_carry holds ok too (read by every pass but the fused in-front one)
  bool maps;          // frame t has error maps: every pixel hit by both is carried
  int base, hmax, nh;
  int npad, nh_pad;  // PaddedWindows(hmax), PaddedWindows(nh)
  int carry_stride;  // doubles per pixel in gt_carry: (carry_ok ? 3 : 2) npad
  uint32_t region_bits;
  const uint32_t* vertex_regions;
  const uint64_t* tri_regions;  // per GT triangle: GtTriangleRegions::shared_mask
  const PredictionWork* preds;
  int num_preds;
  int block;  // the block of rows being evaluated (ProcessBlock's copy of the frame's FrameWork)
};

// The GT pass of a segment: x'_{t+h} (u, v and, with kOk, ok) of the pixels [first, end), whose
// hits share one triangle, into gt_carry. The triangle's windows are loaded once per chunk for the
// whole run.
template <ProjKind G, int kStride, bool kOk>
SSME_ALWAYS_INLINE void CarryGtRun(const FrameWork& w, const RayHit* hits, int first, int end,
                                   double* carry) {
  const int stride = kStride > 0 ? kStride : w.gt_ring->stride();
  const Triangle& tri = w.gt_tris[hits[first].prim];
  ChunkData<G> d;
  for (int chunk = 0; chunk < w.npad; chunk += kLanes) {
    d.Load(*w.gt_ring, tri, w.base, chunk, stride);
    for (int i = first; i < end; ++i) {
      Lanes u, v, ok;
      d.Project(hits[i].u, hits[i].v, &u, &v, &ok);
      double* c = carry + static_cast<size_t>(i) * w.carry_stride + chunk;
      StoreLanes(c, u);
      StoreLanes(c + w.npad, v);
      if constexpr (kOk) StoreLanes(c + 2 * w.npad, ok);
    }
  }
}

template <int kStride, bool kOk>
SSME_ALWAYS_INLINE void CarryGtRun(const FrameWork& w, const RayHit* hits, int first, int end,
                                   double* carry) {
  switch (w.gt_kind) {
    case ProjKind::kPinhole:
      return CarryGtRun<ProjKind::kPinhole, kStride, kOk>(w, hits, first, end, carry);
    case ProjKind::kPinholeDistorted:
      return CarryGtRun<ProjKind::kPinholeDistorted, kStride, kOk>(w, hits, first, end, carry);
    default:
      return CarryGtRun<ProjKind::kOrtho, kStride, kOk>(w, hits, first, end, carry);
  }
}

// The GT pass of the segment's first n pixels.
SSME_ALWAYS_INLINE void CarryGtSegment(const FrameWork& w, int n, ThreadScratch* s) {
  const RayHit* hits = s->seg_gt.data();
  double* carry = s->gt_carry();
  if (w.gt_kind == ProjKind::kMixed) {  // carry_ok is set: the general pass, pixel by pixel
    for (int i = 0; i < n; ++i) {
      double* c = carry + static_cast<size_t>(i) * w.carry_stride;
      CarryAndProject(*w.gt_ring, w.gt_tris[hits[i].prim], hits[i], w.base, w.npad, w.gt_kind, c,
                      c + w.npad, c + 2 * w.npad);
    }
    return;
  }
  for (int first = 0; first < n;) {
    int end = first + 1;
    while (end < n && hits[end].prim == hits[first].prim) ++end;
    if (!w.fixed_stride) {
      CarryGtRun<0, true>(w, hits, first, end, carry);
    } else if (w.carry_ok) {
      CarryGtRun<kFixedStride, true>(w, hits, first, end, carry);
    } else {
      CarryGtRun<kFixedStride, false>(w, hits, first, end, carry);
    }
    first = end;
  }
}

// The fused pass of one prediction over a run of segment pixels (run[0..n), in pixel order) whose
// predicted hits share one triangle and one mask slot: per chunk of kLanes windows, the
// triangle's 9 coordinate vectors are loaded once for the whole run, then every pixel of the run
// is carried, projected, compared with its x'_{t+h} from gt_carry and accumulated
// (msum[h] += err[h], mcount[h] += valid[h]) without going through memory. Written with GCC
// vector types, so each clone of ProcessBlock gets its own width; the projections are ChunkData's,
// as in the general pass, the comparison's operations and their order are those of CompareFlows,
// and x_0 is lane 0 of the first chunk, so the results are bit-identical to the general pass.
// kInFront (PredictionWork::in_front): ok = 1 in every lane of both meshes, so a pixel's weight
// ok0 gok pok present is `present`: the same bits without the per-lane depth tests.
template <ProjKind P, int kStride, bool kInFront>
SSME_ALWAYS_INLINE void CarryCompareRun(const FrameWork& w, const PredictionWork& pw,
                                        const RayHit* hits, const double* carry, const int* run,
                                        int n, double* mask_sum, double* mask_count) {
  const int stride = kStride > 0 ? kStride : pw.ring->stride();
  const Triangle& ptri = pw.tris[hits[run[0]].prim];
  const int npad = w.npad, carry_stride = w.carry_stride;
  double du0[kSegment], dv0[kSegment], ok0[kSegment];
  ChunkData<P> pd;
  for (int chunk = 0; chunk < npad; chunk += kLanes) {
    pd.Load(*pw.ring, ptri, w.base, chunk, stride);
    const Lanes present = LoadLanes(pw.present_h + chunk);
    // The run's sums stay in registers over its pixels: the same additions, in the same order,
    // as msum[h] += err[h] pixel by pixel.
    Lanes sum = LoadLanes(mask_sum + chunk), count = LoadLanes(mask_count + chunk);
    for (int j = 0; j < n; ++j) {
      const int i = run[j];
      const double* g = carry + static_cast<size_t>(i) * carry_stride + chunk;
      const Lanes gu = LoadLanes(g), gv = LoadLanes(g + npad);
      Lanes pu, pv, pok;
      pd.Project(hits[i].u, hits[i].v, &pu, &pv, &pok);
      if (chunk == 0) {  // window h = 0 is x_0
        du0[j] = pu[0] - gu[0], dv0[j] = pv[0] - gv[0];
        if constexpr (!kInFront) ok0[j] = g[2 * npad] * pok[0];
      }
      const Lanes ex = (pu - gu) - du0[j];
      const Lanes ey = (pv - gv) - dv0[j];
      const Lanes e = Sqrt(Fma(ex, ex, ey * ey));
      if constexpr (kInFront) {
        sum += Select(present, e, Splat(0.0));
      } else {
        const Lanes gok = LoadLanes(g + 2 * npad);
        const Lanes v = ok0[j] * gok * pok * present;
        sum += Select(v, e, Splat(0.0));
        count += v;
      }
    }
    // In front, every pixel's weight is `present` (0 or 1): the run adds n of them at once. The
    // counts are small integers, exact in doubles in any order.
    if constexpr (kInFront) count += static_cast<double>(n) * present;
    StoreLanes(mask_sum + chunk, sum);
    StoreLanes(mask_count + chunk, count);
  }
}

template <int kStride, bool kInFront>
SSME_ALWAYS_INLINE void FusedRun(const FrameWork& w, const PredictionWork& pw, const RayHit* hits,
                                 const double* carry, const int* run, int n, double* sum,
                                 double* count) {
  switch (pw.kind) {
    case ProjKind::kPinhole:
      return CarryCompareRun<ProjKind::kPinhole, kStride, kInFront>(w, pw, hits, carry, run, n, sum,
                                                                    count);
    case ProjKind::kPinholeDistorted:
      return CarryCompareRun<ProjKind::kPinholeDistorted, kStride, kInFront>(w, pw, hits, carry,
                                                                             run, n, sum, count);
    default:
      return CarryCompareRun<ProjKind::kOrtho, kStride, kInFront>(w, pw, hits, carry, run, n, sum,
                                                                  count);
  }
}

// The general pass of one prediction at one segment pixel: carried slot by slot (any camera
// kinds), compared by CompareFlows, with the error map's per-pixel outputs.
SSME_ALWAYS_INLINE void GeneralPixel(const FrameWork& w, const PredictionWork& pw, const RayHit& p,
                                     const double* g, size_t index, double* __restrict msum,
                                     double* __restrict mcount, ThreadScratch* s) {
  const int npad = w.npad, hmax = w.hmax;
  const double* gu = g;
  const double* gv = g + npad;
  const double* pu = s->pu.data();
  const double* pv = s->pv.data();
  const double* err = s->err.data();
  const double* valid = s->valid.data();
  CarryAndProject(*pw.ring, pw.tris[p.prim], p, w.base, npad, pw.kind, s->pu.data(), s->pv.data(),
                  s->pok.data());
  CompareFlows(npad, gu, gv, g + 2 * npad, pu, pv, s->pok.data(), pw.present_h, s->err.data(),
               s->valid.data());
  const double gu0 = gu[0], gv0 = gv[0], pu0 = pu[0], pv0 = pv[0];
  // Masked lanes add exact zeros.
  for (int h = 0; h < npad; ++h) {
    msum[h] += err[h];
    mcount[h] += valid[h];
  }
  if (pw.map != nullptr) {
    double total = 0, windows = 0;
    for (int h = 1; h <= hmax; ++h) {
      total += err[h];
      windows += valid[h];
    }
    pw.map->windows[index] = static_cast<int>(windows);
    if (windows > 0) pw.map->mean_epe[index] = static_cast<float>(total / windows);
    const int fh = pw.flow_h;
    if (fh > 0 && valid[fh] != 0) {
      pw.map->gt_flow[2 * index] = static_cast<float>(gu[fh] - gu0);
      pw.map->gt_flow[2 * index + 1] = static_cast<float>(gv[fh] - gv0);
      pw.map->pred_flow[2 * index] = static_cast<float>(pu[fh] - pu0);
      pw.map->pred_flow[2 * index + 1] = static_cast<float>(pv[fh] - pv0);
    }
  }
}

// A segment: the GT pass once (in windows), then each prediction's pass over the segment's pixels,
// in pixel order: it counts the pixels it hits (coverage) and carries and compares them, so each
// prediction's sums get the additions of an evaluation of it alone, in the same order. The fused
// pass groups a prediction's pixels into runs of one predicted triangle and one mask slot (a run
// may skip pixels of the segment the prediction does not hit). One function per clone, called
// once per segment: inlined into ProcessBlock, its kernels tripled the file's compile time.
SSME_KERNEL_CLONES __attribute__((noinline)) void FlushSegment(const FrameWork& w,
                                                               ThreadScratch* s) {
  const int n = s->seg_n;
  s->seg_n = 0;
  if (n == 0) return;
  if (w.hmax > 0) CarryGtSegment(w, n, s);
  const double* carry = s->gt_carry();
  const int nh_pad = w.nh_pad;
  const size_t block_offset = static_cast<size_t>(w.block) * kBlockRows * w.grid->cols;
  RayHit* hits = s->seg_pred.data();
  for (int m = 0; m < w.num_preds; ++m) {
    const PredictionWork& pw = w.preds[m];
    if (!pw.present || pw.rect.Empty()) continue;
    const RayHit* rows = s->pred_rows[m].data();
    PredictionScratch& ps = s->preds[m];
    int run[kSegment];
    int run_n = 0;
    // Inlined into each clone: a plain lambda is compiled once, for the baseline target (and ran
    // the stage 7x slower).
    auto flush = [&]() SSME_ALWAYS_INLINE_LAMBDA {
      if (run_n == 0) return;
      const size_t slot = static_cast<size_t>(s->seg_slot[run[0]]) * nh_pad;
      double* sum = &ps.mask_sum[slot];
      double* count = &ps.mask_count[slot];
      if (!w.fixed_stride) {
        FusedRun<0, false>(w, pw, hits, carry, run, run_n, sum, count);
      } else if (pw.in_front) {
        FusedRun<kFixedStride, true>(w, pw, hits, carry, run, run_n, sum, count);
      } else {
        FusedRun<kFixedStride, false>(w, pw, hits, carry, run, run_n, sum, count);
      }
      run_n = 0;
    };
    int slot = -1;
    uint64_t both = 0;  // hits in mask slot `slot`, not yet in ps.mask_both
    for (int i = 0; i < n; ++i) {
      const uint32_t in_block = s->seg_in_block[i];
      if (!pw.rect.Contains(s->seg_a[i], s->seg_b[i])) continue;
      const RayHit& p = rows[in_block];
      if (p.prim == kNoHit) continue;
      if (s->seg_slot[i] != slot) {
        if (slot >= 0) ps.mask_both[slot] += both;
        slot = s->seg_slot[i];
        both = 0;
      }
      ++both;
      if (w.hmax == 0) continue;
      hits[i] = p;
      if (!pw.fused) {
        const size_t at = static_cast<size_t>(slot) * nh_pad;
        GeneralPixel(w, pw, p, carry + static_cast<size_t>(i) * w.carry_stride,
                     block_offset + in_block, &ps.mask_sum[at], &ps.mask_count[at], s);
        continue;
      }
      if (run_n > 0 && (p.prim != hits[run[0]].prim || slot != s->seg_slot[run[0]])) flush();
      run[run_n++] = i;
    }
    flush();
    if (slot >= 0) ps.mask_both[slot] += both;
  }
}

// A block's sums start at zero, and its region-mask slots empty.
SSME_ALWAYS_INLINE void StartBlock(BlockPartial* const* parts, int num_preds, ThreadScratch* s) {
  s->masks.clear();
  s->mask_gt.clear();
  s->seg_n = 0;
  for (int m = 0; m < num_preds; ++m) {
    parts[m]->Reset();
    PredictionScratch& ps = s->preds[m];
    ps.mask_both.clear();
    ps.mask_sum.clear();
    ps.mask_count.clear();
  }
}

SSME_KERNEL_CLONES
// The block's hits: sample (a, b)'s at s->gt_rows[(b - kBlockRows block) * grid.cols + a] (and
// s->pred_rows[m]), as PairCast::CastRows writes them; parts[m]: prediction m's partial sums.
// The GT's part of every pixel (its region mask, coverage count and carried points) is done once,
// for every prediction: a pixel enters a segment if a prediction hits it and a region or an error
// map takes it (the coverage of pixels in no region enters no region figure).
void ProcessBlock(const FrameWork& w, BlockPartial* const* parts, ThreadScratch* s) {
  const int num_preds = w.num_preds;
  StartBlock(parts, num_preds, s);
  const SampleGrid& grid = *w.grid;
  const int block = w.block;
  const int nh = w.nh, nh_pad = w.nh_pad;
  const int b_begin = std::max(block * kBlockRows, w.gt_rect.b0);
  const int b_end = std::min((block + 1) * kBlockRows, w.gt_rect.b1);
  const RayHit* gt_rows = s->gt_rows.data();
  int last_mask = -1;
  // The GT-hit count of the current mask slot, kept out of memory until the slot changes: an
  // increment of s->mask_gt[last_mask] per pixel is a store-to-load chain through one address.
  uint64_t gt_here = 0;
  for (int b = b_begin; b < b_end; ++b) {
    for (int a = w.gt_rect.a0; a < w.gt_rect.a1; ++a) {
      const uint32_t in_block = static_cast<uint32_t>(b - block * kBlockRows) * grid.cols + a;
      const RayHit& g = gt_rows[in_block];
      if (g.prim == kNoHit) continue;
      const Triangle& gtri = w.gt_tris[g.prim];
      // Region: the vertex with the largest weight, ties to the first (protocol 2.4); that is the
      // triangle's own mask when its three vertices share one.
      const uint64_t tri_mask = w.tri_regions[g.prim];
      uint32_t mask = static_cast<uint32_t>(tri_mask);
      if (tri_mask == kMixedRegions) {
        const double w1 = g.u, w2 = g.v, w0 = 1.0 - w1 - w2;
        int k = 0;
        double wk = w0;
        if (w1 > wk) k = 1, wk = w1;
        if (w2 > wk) k = 2;
        mask = w.vertex_regions[gtri[k]] & w.region_bits;
      }

      // The pixel's mask slot (masks repeat over neighbouring pixels). Coverage is counted per
      // slot and spread to the regions once per block: counting per region bit here cost ~8% of
      // the stage (a branchy bit loop per pixel).
      if (last_mask < 0 || s->masks[last_mask] != mask) {
        if (last_mask >= 0) s->mask_gt[last_mask] += gt_here;
        gt_here = 0;
        last_mask = -1;
        for (size_t i = 0; i < s->masks.size(); ++i) {
          if (s->masks[i] == mask) last_mask = static_cast<int>(i);
        }
        if (last_mask < 0) {
          last_mask = static_cast<int>(s->masks.size());
          s->masks.push_back(mask);
          s->mask_gt.push_back(0);
          for (int m = 0; m < num_preds; ++m) {
            PredictionScratch& ps = s->preds[m];
            ps.mask_both.push_back(0);
            ps.mask_sum.resize(ps.mask_sum.size() + nh_pad, 0.0);
            ps.mask_count.resize(ps.mask_count.size() + nh_pad, 0.0);
          }
        }
      }
      ++gt_here;
      if (mask == 0 && !w.maps) continue;
      bool hit = false;
      for (int m = 0; m < num_preds && !hit; ++m) {
        const PredictionWork& pw = w.preds[m];
        hit = pw.present && pw.rect.Contains(a, b) && s->pred_rows[m][in_block].prim != kNoHit;
      }
      if (!hit) continue;
      const int n = s->seg_n++;
      s->seg_gt[n] = g;
      s->seg_slot[n] = last_mask;
      s->seg_a[n] = a;
      s->seg_b[n] = b;
      s->seg_in_block[n] = in_block;
      if (n + 1 == kSegment) FlushSegment(w, s);
    }
  }
  FlushSegment(w, s);
  if (last_mask >= 0) s->mask_gt[last_mask] += gt_here;
  for (int m = 0; m < num_preds; ++m) {
    BlockPartial* part = parts[m];
    const PredictionScratch& ps = s->preds[m];
    for (size_t i = 0; i < s->masks.size(); ++i) {
      for (uint32_t bits = s->masks[i]; bits != 0; bits &= bits - 1) {
        part->gt[std::countr_zero(bits)] += s->mask_gt[i];
        part->both[std::countr_zero(bits)] += ps.mask_both[i];
      }
    }
    for (size_t i = 0; i < s->masks.size(); ++i) {
      const double* msum = &ps.mask_sum[i * nh_pad];
      const double* mcount = &ps.mask_count[i * nh_pad];
      for (int h = 1; h <= nh; ++h) part->pixel_windows += static_cast<uint64_t>(mcount[h]);
      for (uint32_t bits = s->masks[i]; bits != 0; bits &= bits - 1) {
        const size_t r = std::countr_zero(bits);
        for (int h = 1; h <= nh; ++h) {
          part->sum[r * nh + h - 1] += msum[h];
          part->count[r * nh + h - 1] += static_cast<uint64_t>(mcount[h]);
        }
      }
    }
  }
}

// The label of prediction m of M in messages: "prediction" alone, else "prediction m".
std::string PredictionLabel(size_t m, size_t num_predictions) {
  return num_predictions == 1 ? std::string("prediction") : fmt::format("prediction {}", m);
}

// Throws for inputs the engine cannot evaluate (protocol 6.4: InputError for data, invalid_argument
// for options the caller validates).
void CheckSsmeInput(const FrameSource& gt, const std::vector<SsmePrediction>& predictions,
                    int width, int height, const SsmeOptions& options) {
  const size_t num_frames = gt.NumFrames();
  for (size_t m = 0; m < predictions.size(); ++m) {
    if (predictions[m].source == nullptr) {
      throw std::invalid_argument(
          fmt::format("ComputeSsmeShared: prediction {} has no frame source", m));
    }
    if (predictions[m].source->NumFrames() != num_frames) {
      throw InputError(fmt::format("{} has {} frame slots, the GT sequence has {} frames",
                                   PredictionLabel(m, predictions.size()),
                                   predictions[m].source->NumFrames(), num_frames));
    }
  }
  if (width <= 0 || height <= 0) {
    throw InputError(fmt::format("invalid evaluation image size {}x{}", width, height));
  }
  if (options.num_windows < 1) {
    throw std::invalid_argument("the number of windows N_H must be >= 1");
  }
  if (options.stride < 1) throw std::invalid_argument("the pixel stride must be >= 1");
  for (const SsmePrediction& p : predictions) {
    if (p.regions.size() > 32) throw InputError("at most 32 regions are supported");
    // The regions are the GT topology's (protocol 2.4), so they are one list for every prediction;
    // only the declared flags differ.
    bool same = p.regions.size() == predictions[0].regions.size();
    for (size_t r = 0; same && r < p.regions.size(); ++r) {
      same = p.regions[r].name == predictions[0].regions[r].name;
    }
    if (!same) {
      throw std::invalid_argument(
          "ComputeSsmeShared: every prediction must list the same regions (the GT's)");
    }
  }
  for (size_t t = 0; t < num_frames; ++t) {
    if (!gt.HasFrame(t)) throw InputError(fmt::format("GT frame {} is missing", gt.FrameName(t)));
  }
}

// Per GT triangle: whether a vertex is in some region, and the region mask its three vertices
// share, or kMixedRegions.
//  - A GT pixel on a triangle with no vertex in a region belongs to no region (protocol 2.4
//    labels it by one of its triangle's vertices), so unless its frame has an error map it needs
//    no predicted ray: the cast skips it (PairCast).
//  - With a shared mask a pixel gets its regions with one load instead of finding the vertex of
//    largest weight, with the same masks (carry+compare ~3% faster on bench_ssme).
struct GtTriangleRegions {
  std::vector<uint8_t> in_region;
  std::vector<uint64_t> shared_mask;
};

GtTriangleRegions ClassifyGtTriangles(const std::vector<Triangle>& triangles,
                                      const uint32_t* vertex_regions, uint32_t region_bits) {
  GtTriangleRegions out;
  out.in_region.assign(triangles.size(), 0);
  out.shared_mask.assign(triangles.size(), kMixedRegions);
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& tri = triangles[i];
    uint32_t m[3];
    for (int k = 0; k < 3; ++k) m[k] = vertex_regions[tri[k]] & region_bits;
    out.in_region[i] = (m[0] | m[1] | m[2]) != 0;
    if (m[0] == m[1] && m[0] == m[2]) out.shared_mask[i] = m[0];
  }
  return out;
}

// Protocol 2.6-2.8 from the per-(region, h) sums of defined EPEs: SSME_h, SSME-bar, coverage, and
// the null reason of a region that gets no SSME, in this order of precedence.
SsmeRegionResult SummarizeRegion(const SsmeRegionInput& region, int nh, const double* epe_sum,
                                 const int* epe_frames, uint64_t gt_pixels, uint64_t both_pixels,
                                 double min_coverage) {
  SsmeRegionResult out;
  out.name = region.name;
  out.gt_pixels = gt_pixels;
  out.both_pixels = both_pixels;
  out.coverage = gt_pixels > 0 ? static_cast<double>(both_pixels) / gt_pixels : 0.0;
  out.ssme_h.assign(nh, std::nullopt);
  out.frames_per_h.assign(epe_frames, epe_frames + nh);
  std::vector<std::optional<double>> ssme_h(nh);
  double total = 0;
  int used = 0;
  for (int h = 0; h < nh; ++h) {
    if (epe_frames[h] > 0) {
      ssme_h[h] = epe_sum[h] / epe_frames[h];
      total += *ssme_h[h];
      ++used;
    }
  }
  if (!region.declared_by_prediction) {
    out.null_reason = "not modelled by the prediction";
  } else if (gt_pixels == 0) {
    out.null_reason = "no GT pixels in region";
  } else if (out.coverage < min_coverage) {
    out.null_reason =
        fmt::format("coverage {:.4f} below min_coverage {}", out.coverage, min_coverage);
  } else if (used == 0) {
    out.null_reason = "no window with a defined EPE";
  } else {
    out.ssme_h = ssme_h;
    out.windows_used = used;
    out.ssme = total / used;
  }
  return out;
}

// One ComputeSsmeShared call: the sliding window of N_H + 1 frames of the GT and of every
// prediction (MeshRing), their Embree scenes (TrackedScene), and per prediction the per-block
// partial sums and the running sums over frames of the defined EPE_{t:t+h,r} (protocol 2.5-2.6).
// Run() evaluates frame after frame; per block, the GT is cast and carried once and each
// prediction compared against it (ProcessBlock). Every sum of a prediction is reduced in the
// order of an evaluation of that prediction alone, so the results do not depend on the thread
// count or on the other predictions.
class SsmeEvaluation {
 public:
  SsmeEvaluation(const FrameSource& gt, const std::vector<SsmePrediction>& predictions, int width,
                 int height, const std::vector<uint32_t>& gt_vertex_regions,
                 const SsmeOptions& options)
      : gt_vertex_regions_(gt_vertex_regions),
        options_(options),
        gt_(gt),
        num_frames_(gt_.NumFrames()),
        num_regions_(static_cast<int>(predictions[0].regions.size())),
        region_bits_(num_regions_ == 32 ? 0xFFFFFFFFu : ((uint32_t{1} << num_regions_) - 1)),
        nh_(options.num_windows),
        // N_H + 1 live frames; at least kFixedSlots slots (see kFixedStride).
        slots_(std::max(nh_ + 1, kFixedSlots)),
        threads_(options.num_threads > 0 ? options.num_threads : omp_get_max_threads()),
        grid_(width, height, options.stride),
        gt_ring_(gt_, slots_, "GT"),
        num_blocks_((grid_.rows + kBlockRows - 1) / kBlockRows) {
    for (size_t m = 0; m < predictions.size(); ++m) {
      entries_.push_back(std::make_unique<Entry>(predictions[m], slots_,
                                                 PredictionLabel(m, predictions.size()),
                                                 num_regions_, nh_, num_blocks_));
    }
    scratches_.reserve(threads_);
    for (int i = 0; i < threads_; ++i) {
      scratches_.emplace_back(PaddedWindows(nh_), static_cast<size_t>(kBlockRows) * grid_.cols,
                              entries_.size());
    }
    // Rings whose sources are one object load in turn, in one group (FrameSource::LoadFrame may
    // run concurrently for different sources only); the groups load at once.
    std::vector<const FrameSource*> sources = {&gt_};
    for (const auto& e : entries_) sources.push_back(&e->source);
    for (size_t i = 0; i < sources.size(); ++i) {
      size_t g = 0;
      while (g < load_groups_.size() && sources[load_groups_[g][0]] != sources[i]) ++g;
      if (g == load_groups_.size()) load_groups_.emplace_back();
      load_groups_[g].push_back(i);
    }
  }

  std::vector<SsmeSequenceResult> Run() {
    for (auto& e : entries_) {
      for (size_t t = 0; t < num_frames_; ++t) {
        if (!e->source.HasFrame(t)) e->result.missing_frames.push_back(t);
      }
    }
    LoadFrames(0, std::min<size_t>(num_frames_, nh_ + 1));
    if (num_frames_ > 0 && gt_vertex_regions_.size() != gt_ring_.num_vertices()) {
      throw InputError(fmt::format("the GT topology labels {} vertices, the GT meshes have {}",
                                   gt_vertex_regions_.size(), gt_ring_.num_vertices()));
    }
    if (num_frames_ > 0) {
      gt_triangles_ = ClassifyGtTriangles(gt_.Triangles(), gt_vertex_regions_.data(), region_bits_);
    }
    for (size_t t = 0; t < num_frames_; ++t) {
      // Slot of frame t - 1, no longer needed, takes frame t + N_H.
      if (t > 0 && t + nh_ < num_frames_) LoadFrames(t + nh_, t + nh_ + 1);
      EvaluateFrame(t);
    }
    std::vector<SsmeSequenceResult> results;
    for (auto& e : entries_) {
      for (int r = 0; r < num_regions_; ++r) {
        const size_t first = static_cast<size_t>(r) * nh_;
        e->result.regions.push_back(SummarizeRegion(e->regions[r], nh_, &e->epe_sum[first],
                                                    &e->epe_frames[first], e->gt_pixels[r],
                                                    e->both_pixels[r], options_.min_coverage));
      }
      e->result.timing = timing_;
      results.push_back(std::move(e->result));
    }
    return results;
  }

 private:
  // One prediction: its ring and scene, and its sums (as one ComputeSsme call holds them).
  struct Entry {
    Entry(const SsmePrediction& p, int slots, const std::string& what, int num_regions, int nh,
          int num_blocks)
        : source(*p.source),
          regions(p.regions),
          ring(source, slots, what),
          tracked(source.Triangles()),
          epe_sum(static_cast<size_t>(num_regions) * nh, 0.0),
          epe_frames(static_cast<size_t>(num_regions) * nh, 0),
          gt_pixels(num_regions, 0),
          both_pixels(num_regions, 0),
          partials(num_blocks) {
      for (BlockPartial& part : partials) {
        part.sum.resize(static_cast<size_t>(num_regions) * nh);
        part.count.resize(static_cast<size_t>(num_regions) * nh);
        part.gt.resize(num_regions);
        part.both.resize(num_regions);
      }
    }
    const FrameSource& source;
    const std::vector<SsmeRegionInput>& regions;
    MeshRing ring;
    TrackedScene tracked;  // the prediction's Embree scene, refitted frame to frame
    RayTable table;
    // [region * N_H + h - 1]: the sum over frames t of the defined EPE_{t:t+h,r}, and their count.
    std::vector<double> epe_sum;
    std::vector<int> epe_frames;
    std::vector<uint64_t> gt_pixels, both_pixels;  // coverage counts per region (protocol 2.8)
    std::vector<BlockPartial> partials;            // [block]
    SsmeSequenceResult result;
    // Frame t's: the scene (nullptr: frame missing), the error map, the present flags of t + h.
    const ViewScene* scene = nullptr;
    ErrorMap* map = nullptr;
    std::vector<double> present_h;
  };

  // Runs task(i) for i in [0, n), at once on up to threads_ threads when `parallel`. The first
  // exception in index order is rethrown, as when run in order.
  template <class Task>
  void ForEach(bool parallel, size_t n, Task&& task) {
    std::vector<std::exception_ptr> errors(n);
    const auto guarded = [&](size_t i) {
      try {
        task(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    };
    if (parallel && n > 1 && threads_ > 1) {
      const int threads = static_cast<int>(std::min<size_t>(n, threads_));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
      for (size_t i = 0; i < n; ++i) guarded(i);
    } else {
      for (size_t i = 0; i < n; ++i) guarded(i);
    }
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
  }

  MeshRing& Ring(size_t i) { return i == 0 ? gt_ring_ : entries_[i - 1]->ring; }

  // Loads frames [begin, end) of every ring: the groups at once (the serial part of a frame, ~8%
  // of a 2-thread run when the GT and one prediction load one after the other). The first error
  // in the order GT, predictions wins, as when loaded in that order.
  void LoadFrames(size_t begin, size_t end) {
    const auto clock = std::chrono::steady_clock::now();
    std::vector<std::exception_ptr> errors(1 + entries_.size());
    for (size_t f = begin; f < end; ++f) {
      ForEach(true, load_groups_.size(), [&](size_t g) {
        for (size_t i : load_groups_[g]) {
          try {
            Ring(i).Load(f);
          } catch (...) {
            errors[i] = std::current_exception();
            return;
          }
        }
      });
      for (const std::exception_ptr& e : errors) {
        if (e) std::rethrow_exception(e);
      }
    }
    timing_.load += Seconds(clock);
  }

  // The error map of frame t for `result` if one is requested (protocol 2.11), else nullptr.
  ErrorMap* StartErrorMap(size_t t, SsmeSequenceResult* result) {
    for (int frame : options_.error_map_frames) {
      if (frame < 0 || static_cast<size_t>(frame) != t) continue;
      ErrorMap& m = result->error_maps.emplace_back();
      m.frame = frame;
      m.width = grid_.cols;
      m.height = grid_.rows;
      m.mean_epe.assign(grid_.Size(), std::numeric_limits<float>::quiet_NaN());
      m.windows.assign(grid_.Size(), 0);
      if (options_.flow_h >= 1 && options_.flow_h <= nh_) {
        m.flow_h = options_.flow_h;
        m.gt_flow.assign(2 * grid_.Size(), std::numeric_limits<float>::quiet_NaN());
        m.pred_flow.assign(2 * grid_.Size(), std::numeric_limits<float>::quiet_NaN());
      }
      return &m;
    }
    return nullptr;
  }

  // Frame t: cast the GT and every prediction, carry the GT's hits over the windows
  // h = 1..min(N_H, F-1-t) and compare each prediction's with them (ProcessBlock), then add the
  // frame's EPEs to each prediction's sums.
  void EvaluateFrame(size_t t) {
    const int hmax = static_cast<int>(std::min<size_t>(nh_, num_frames_ - 1 - t));
    const int base = static_cast<int>(t % slots_);
    const size_t num_preds = entries_.size();
    const ViewScene* gt_scene = nullptr;
    auto clock = std::chrono::steady_clock::now();
    ForEach(true, 1 + num_preds, [&](size_t i) {
      if (i == 0) {
        gt_scene = &gt_tracked_.Update(gt_ring_.view_float(t));
        return;
      }
      Entry& e = *entries_[i - 1];
      e.scene = e.ring.Present(t) ? &e.tracked.Update(e.ring.view_float(t)) : nullptr;
    });
    timing_.build += Seconds(clock);
    // Before the cast: a frame with a map casts every predicted ray.
    bool maps = false;
    for (auto& e : entries_) {
      e->map = StartErrorMap(t, &e->result);
      maps = maps || e->map != nullptr;
    }
    clock = std::chrono::steady_clock::now();
    std::vector<CastTarget> pred_targets;
    for (auto& e : entries_) {
      pred_targets.push_back(CastTarget{e->scene, &e->ring.camera(t), &e->table, nullptr});
    }
    const PairCast cast(CastTarget{gt_scene, &gt_ring_.camera(t), &gt_table_, nullptr},
                        pred_targets, grid_, threads_,
                        maps ? nullptr : gt_triangles_.in_region.data());
    const int npad = PaddedWindows(hmax);
    const bool gt_in_front = gt_ring_.InFront(base, npad);
    const ProjKind gt_kind = gt_ring_.WindowKind(base, hmax);
    const bool fixed_stride = gt_ring_.stride() == kFixedStride;  // every ring has slots_ slots
    bool carry_ok = gt_kind == ProjKind::kMixed || !fixed_stride;
    std::vector<PredictionWork> preds(num_preds);
    for (size_t m = 0; m < num_preds; ++m) {
      Entry& e = *entries_[m];
      e.present_h.assign(npad, 0.0);
      for (int h = 1; h <= hmax; ++h) e.present_h[h] = e.ring.Present(t + h) ? 1.0 : 0.0;
      PredictionWork& pw = preds[m];
      pw.ring = &e.ring;
      pw.tris = e.source.Triangles().data();
      pw.present = e.ring.Present(t);
      pw.rect = cast.pred_rect(m);
      pw.kind = e.ring.WindowKind(base, hmax);
      pw.in_front = gt_in_front && e.ring.InFront(base, npad);
      pw.fused = e.map == nullptr && pw.kind != ProjKind::kMixed;
      pw.present_h = e.present_h.data();
      pw.map = e.map;
      pw.flow_h = e.map != nullptr && e.map->flow_h <= hmax ? e.map->flow_h : 0;
      carry_ok = carry_ok || !pw.fused || !pw.in_front;
    }
    const SampleRect gt_rect = cast.gt_rect();
    const FrameWork work{
        .grid = &grid_,
        .gt_rect = gt_rect,
        .gt_tris = gt_.Triangles().data(),
        .gt_ring = &gt_ring_,
        .gt_kind = gt_kind,
        .fixed_stride = fixed_stride,
        .carry_ok = carry_ok,
        .maps = maps,
        .base = base,
        .hmax = hmax,
        .nh = nh_,
        .npad = npad,
        .nh_pad = PaddedWindows(nh_),
        .carry_stride = (carry_ok ? 3 : 2) * npad,
        .region_bits = region_bits_,
        .vertex_regions = gt_vertex_regions_.data(),
        .tri_regions = gt_triangles_.shared_mask.data(),
        .preds = preds.data(),
        .num_preds = static_cast<int>(num_preds),
        .block = 0,
    };
    const int block_first = gt_rect.Empty() ? 0 : gt_rect.b0 / kBlockRows;
    const int block_last = gt_rect.Empty() ? 0 : (gt_rect.b1 + kBlockRows - 1) / kBlockRows;
    double cast_seconds = 0, evaluate_seconds = 0;
    CastAndCompareBlocks(cast, work, block_first, block_last, &cast_seconds, &evaluate_seconds);
    for (auto& e : entries_) AddFrameEpe(block_first, block_last, e.get());
    const double loop = Seconds(clock);
    const double busy = cast_seconds + evaluate_seconds;
    const double cast_share = busy > 0 ? cast_seconds / busy : 0.5;
    timing_.cast += loop * cast_share;
    timing_.evaluate += loop * (1 - cast_share);
  }

  // A thread casts a block's rows into its own buffers and evaluates the block at once, while the
  // hits are in cache: frame-sized hit arrays cost the 2-thread cast ~10% in memory traffic
  // (bench_ssme). Each stage's time is summed over the threads; the caller splits the loop's wall
  // time between the stages in that ratio.
  void CastAndCompareBlocks(const PairCast& cast, const FrameWork& work, int block_first,
                            int block_last, double* cast_seconds_out,
                            double* evaluate_seconds_out) {
    double cast_seconds = 0, evaluate_seconds = 0;
    for (ThreadScratch& s : scratches_) std::fill(s.rays.begin(), s.rays.end(), 0);
#pragma omp parallel num_threads(threads_) reduction(+ : cast_seconds, evaluate_seconds)
    {
      ThreadScratch& scratch = scratches_[omp_get_thread_num()];
      const PairCast::StreamsPtr streams = cast.NewStreams();
      std::vector<RayHit*> pred_rows;
      for (std::vector<RayHit>& rows : scratch.pred_rows) pred_rows.push_back(rows.data());
      std::vector<BlockPartial*> parts(entries_.size());
#pragma omp for schedule(dynamic, 1)
      for (int block = block_first; block < block_last; ++block) {
        const auto start = std::chrono::steady_clock::now();
        cast.CastRows(block * kBlockRows, (block + 1) * kBlockRows, streams.get(),
                      scratch.gt_rows.data(), pred_rows.data(), scratch.rays.data());
        const auto cast_end = std::chrono::steady_clock::now();
        for (size_t m = 0; m < entries_.size(); ++m) parts[m] = &entries_[m]->partials[block];
        FrameWork block_work = work;
        block_work.block = block;
        ProcessBlock(block_work, parts.data(), &scratch);
        cast_seconds += std::chrono::duration<double>(cast_end - start).count();
        evaluate_seconds += Seconds(cast_end);
      }
    }
    // Each prediction's rays_cast counts the GT's rays too, as when evaluated alone.
    for (const ThreadScratch& s : scratches_) {
      for (size_t m = 0; m < entries_.size(); ++m) {
        entries_[m]->result.rays_cast += s.rays[0] + s.rays[1 + m];
        entries_[m]->result.gt_rays_cast += s.rays[0];
      }
    }
    *cast_seconds_out = cast_seconds;
    *evaluate_seconds_out = evaluate_seconds;
  }

  // Fixed-order reduction over the frame's blocks, then each defined EPE_{t:t+h,r} (a mean over
  // the frame's pixels, protocol 2.5) into the sums of the SSME_h means (protocol 2.6).
  void AddFrameEpe(int block_first, int block_last, Entry* e) {
    std::vector<double> sum(static_cast<size_t>(num_regions_) * nh_, 0.0);
    std::vector<uint64_t> count(static_cast<size_t>(num_regions_) * nh_, 0);
    for (int block = block_first; block < block_last; ++block) {
      const BlockPartial& part = e->partials[block];
      for (size_t i = 0; i < sum.size(); ++i) {
        sum[i] += part.sum[i];
        count[i] += part.count[i];
      }
      for (int r = 0; r < num_regions_; ++r) {
        e->gt_pixels[r] += part.gt[r];
        e->both_pixels[r] += part.both[r];
      }
      e->result.pixel_windows += part.pixel_windows;
    }
    for (size_t i = 0; i < sum.size(); ++i) {
      if (count[i] > 0) {
        e->epe_sum[i] += sum[i] / static_cast<double>(count[i]);
        ++e->epe_frames[i];
      }
    }
  }

  const std::vector<uint32_t>& gt_vertex_regions_;
  const SsmeOptions& options_;
  const FrameSource& gt_;
  const size_t num_frames_;
  const int num_regions_;
  const uint32_t region_bits_;
  const int nh_;
  const int slots_;
  const int threads_;
  const SampleGrid grid_;
  MeshRing gt_ring_;
  const int num_blocks_;
  TrackedScene gt_tracked_{gt_.Triangles()};  // the GT's Embree scene, refitted frame to frame
  RayTable gt_table_;
  GtTriangleRegions gt_triangles_;
  std::vector<std::unique_ptr<Entry>> entries_;   // [m]; not moved: the rings keep references
  std::vector<std::vector<size_t>> load_groups_;  // ring indices (0: GT, 1 + m: prediction m)
  std::vector<ThreadScratch> scratches_;
  SsmeSequenceResult::Timing timing_;
};

}  // namespace

std::vector<SsmeSequenceResult> ComputeSsmeShared(const FrameSource& gt,
                                                  const std::vector<SsmePrediction>& predictions,
                                                  int width, int height,
                                                  const std::vector<uint32_t>& gt_vertex_regions,
                                                  const SsmeOptions& options) {
  CheckSsmeInput(gt, predictions, width, height, options);
  if (predictions.empty()) return {};
  return SsmeEvaluation(gt, predictions, width, height, gt_vertex_regions, options).Run();
}

SsmeSequenceResult ComputeSsme(const SsmeInput& input, const SsmeOptions& options) {
  if (input.gt == nullptr || input.pred == nullptr) {
    throw std::invalid_argument("ComputeSsme: gt and pred sources are required");
  }
  return std::move(ComputeSsmeShared(*input.gt, {SsmePrediction{input.pred, input.regions}},
                                     input.width, input.height, input.gt_vertex_regions,
                                     options)[0]);
}

}  // namespace ssme

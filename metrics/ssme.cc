#include "metrics/ssme.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <optional>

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
// Runs gt() and pred() at once when two threads are allowed: the GT and prediction halves of a
// frame's serial work (ring loads, Embree scene builds), ~8% of a 2-thread run when done one after
// the other. FrameSource::LoadFrame may run concurrently for different sources (core/sequence.h);
// `parallel` is false when both halves read one source. The GT half's exception wins, as when run
// in order.
template <class Gt, class Pred>
void BothHalves(bool parallel, Gt&& gt, Pred&& pred) {
  if (!parallel) {
    gt();
    pred();
    return;
  }
  std::exception_ptr errors[2];
#pragma omp parallel sections num_threads(2)
  {
#pragma omp section
    try {
      gt();
    } catch (...) {
      errors[0] = std::current_exception();
    }
#pragma omp section
    try {
      pred();
    } catch (...) {
      errors[1] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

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
  MeshRing(const FrameSource& source, int num_slots, const char* what)
      : source_(source), what_(what), slots_(num_slots), stride_(2 * num_slots + kLanes) {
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
  const char* what_;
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

// The fast path, over a run of pixels whose GT hits share one triangle and whose predicted hits
// share one triangle: per chunk of kLanes windows, the 2 x 9 coordinate vectors of the two
// triangles are loaded once for the whole run, then every pixel of the run is carried, projected,
// compared and accumulated (msum[h] += err[h], mcount[h] += valid[h]) without going through
// memory. One vertex load per coordinate per pixel bound the per-pixel kernel (sharing the loads
// of one vertex for all three cut it by 18%). Written with GCC vector types, so each clone of
// ProcessBlock gets its own width; the projections are ChunkData's, as in the general path, the
// comparison's operations and their order are those of CompareFlows, and x_0 is lane 0 of the
// first chunk, so the results are bit-identical to the general path.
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
  for (int l = 0; l < kLanes; ++l) r[l] = __builtin_fma(a[l], b[l], c[l]);
  return r;
}

constexpr int kMaxRun = 16;

// FrameWork::tri_regions of a GT triangle whose vertices have different region masks (masks use
// bits 0..31).
constexpr uint64_t kMixedRegions = uint64_t{1} << 32;

// Pixels of one run: one GT triangle, one predicted triangle, one mask slot; Embree's (u, v) of
// each mesh's hit per pixel ([0]: u, [1]: v).
struct PixelRun {
  uint32_t gt_prim = kNoHit, pred_prim = kNoHit;
  int slot = -1;
  int n = 0;
  double gb[2][kMaxRun], pb[2][kMaxRun];
};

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

// Per block of kBlockRows sample rows: sums of |f - f'| and counts per (region, h), and the
// coverage counts per region. Within the block, windows are first summed per distinct region
// mask (a pixel adds its N_H values once, not once per region), then spread to the regions.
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

// Per thread. The per-mask sums and coverage counts live here, not in the block's BlockPartial:
// the blocks' small arrays share cache lines, and the threads work on neighbouring blocks, so
// counting in place was false sharing on every pixel (2-thread speed-up of the stage 1.34x).
// One per thread for the whole sequence, side by side in a vector: aligned to cache lines, so the
// threads' vector headers (changed by push_back and resize) never share one.
struct alignas(64) ThreadScratch {
  std::vector<double> gu, gv, gok, pu, pv, pok, err, valid;
  std::vector<RayHit> gt_rows, pred_rows;    // the block's hits (ProcessBlock)
  std::vector<uint32_t> masks;               // distinct masks seen in the block
  std::vector<uint64_t> mask_gt, mask_both;  // [mask]: coverage counts (GT hit, both hit)
  std::vector<double> mask_sum, mask_count;  // [mask * PaddedWindows(N_H) + h]
  // n: PaddedWindows(N_H); block_samples: the samples of one block of rows.
  ThreadScratch(int n, size_t block_samples)
      : gu(n),
        gv(n),
        gok(n),
        pu(n),
        pv(n),
        pok(n),
        err(n),
        valid(n),
        gt_rows(block_samples),
        pred_rows(block_samples) {}
};

// Everything a block needs about frame t.
struct FrameWork {
  const SampleGrid* grid;
  SampleRect gt_rect, pred_rect;
  bool pred_present;
  const Triangle* gt_tris;
  const Triangle* pred_tris;
  const MeshRing* gt_ring;
  const MeshRing* pred_ring;
  ProjKind gt_kind, pred_kind;
  bool in_front;  // MeshRing::InFront for both meshes over the slots the kernel reads
  int base, hmax, nh;
  int npad, nh_pad;  // PaddedWindows(hmax), PaddedWindows(nh)
  uint32_t region_bits;
  const uint32_t* vertex_regions;
  const uint64_t* tri_regions;  // per GT triangle: see ComputeSsme's gt_tri_regions
  // [h], h < npad: 1 if the predicted frame t + h is present and 1 <= h <= hmax, else 0.
  const double* pred_present_h;
  ErrorMap* map;
  int flow_h;
};

// kInFront (FrameWork::in_front): ok = 1 in every lane of both meshes, so a pixel's weight
// ok0 gok pok present is `present`: the same bits without the per-lane depth tests.
template <ProjKind G, ProjKind P, int kStride, bool kInFront>
SSME_ALWAYS_INLINE void CarryCompareRun(const FrameWork& w, const PixelRun& run, double* mask_sum,
                                        double* mask_count, int nh_pad) {
  const int stride = kStride > 0 ? kStride : w.gt_ring->stride();
  const int pred_stride = kStride > 0 ? kStride : w.pred_ring->stride();
  const Triangle& gtri = w.gt_tris[run.gt_prim];
  const Triangle& ptri = w.pred_tris[run.pred_prim];
  double du0[kMaxRun], dv0[kMaxRun], ok0[kMaxRun];
  ChunkData<G> gd;
  ChunkData<P> pd;
  for (int chunk = 0; chunk < w.npad; chunk += kLanes) {
    gd.Load(*w.gt_ring, gtri, w.base, chunk, stride);
    pd.Load(*w.pred_ring, ptri, w.base, chunk, pred_stride);
    const Lanes present = LoadLanes(w.pred_present_h + chunk);
    // The run's sums stay in registers over its pixels: the same additions, in the same order,
    // as msum[h] += err[h] pixel by pixel.
    double* msum = mask_sum + static_cast<size_t>(run.slot) * nh_pad + chunk;
    double* mcount = mask_count + static_cast<size_t>(run.slot) * nh_pad + chunk;
    Lanes sum = LoadLanes(msum), count = LoadLanes(mcount);
    for (int i = 0; i < run.n; ++i) {
      Lanes gu, gv, gok, pu, pv, pok;
      gd.Project(run.gb[0][i], run.gb[1][i], &gu, &gv, &gok);
      pd.Project(run.pb[0][i], run.pb[1][i], &pu, &pv, &pok);
      if (chunk == 0) {  // window h = 0 is x_0
        du0[i] = pu[0] - gu[0], dv0[i] = pv[0] - gv[0];
        if constexpr (!kInFront) ok0[i] = gok[0] * pok[0];
      }
      const Lanes ex = (pu - gu) - du0[i];
      const Lanes ey = (pv - gv) - dv0[i];
      const Lanes e = Sqrt(Fma(ex, ex, ey * ey));
      if constexpr (kInFront) {
        sum += Select(present, e, Splat(0.0));
      } else {
        const Lanes v = ok0[i] * gok * pok * present;
        sum += Select(v, e, Splat(0.0));
        count += v;
      }
    }
    // In front, every pixel's weight is `present` (0 or 1): the run adds n of them at once. The
    // counts are small integers, exact in doubles in any order.
    if constexpr (kInFront) count += static_cast<double>(run.n) * present;
    StoreLanes(msum, sum);
    StoreLanes(mcount, count);
  }
}

template <ProjKind G, int kStride, bool kInFront>
SSME_ALWAYS_INLINE void FusedRun(const FrameWork& w, const PixelRun& run, ThreadScratch* s,
                                 int nh_pad) {
  double* sum = s->mask_sum.data();
  double* count = s->mask_count.data();
  switch (w.pred_kind) {
    case ProjKind::kPinhole:
      CarryCompareRun<G, ProjKind::kPinhole, kStride, kInFront>(w, run, sum, count, nh_pad);
      break;
    case ProjKind::kPinholeDistorted:
      CarryCompareRun<G, ProjKind::kPinholeDistorted, kStride, kInFront>(w, run, sum, count,
                                                                         nh_pad);
      break;
    default:
      CarryCompareRun<G, ProjKind::kOrtho, kStride, kInFront>(w, run, sum, count, nh_pad);
  }
}

template <int kStride, bool kInFront>
SSME_ALWAYS_INLINE void FusedRun(const FrameWork& w, const PixelRun& run, ThreadScratch* s,
                                 int nh_pad) {
  switch (w.gt_kind) {
    case ProjKind::kPinhole:
      FusedRun<ProjKind::kPinhole, kStride, kInFront>(w, run, s, nh_pad);
      break;
    case ProjKind::kPinholeDistorted:
      FusedRun<ProjKind::kPinholeDistorted, kStride, kInFront>(w, run, s, nh_pad);
      break;
    default:
      FusedRun<ProjKind::kOrtho, kStride, kInFront>(w, run, s, nh_pad);
  }
}

// A block's sums start at zero, and its region-mask slots empty.
SSME_ALWAYS_INLINE void StartBlock(BlockPartial* part, ThreadScratch* s) {
  part->Reset();
  s->masks.clear();
  s->mask_gt.clear();
  s->mask_both.clear();
  s->mask_sum.clear();
  s->mask_count.clear();
}

SSME_KERNEL_CLONES
// The block's hits: sample (a, b)'s at gt_rows[(b - kBlockRows block) * grid.cols + a] (and
// pred_rows), as PairCast::CastRows writes them.
void ProcessBlock(const FrameWork& w, int block, const RayHit* gt_rows, const RayHit* pred_rows,
                  BlockPartial* part, ThreadScratch* s) {
  StartBlock(part, s);
  const SampleGrid& grid = *w.grid;
  const int nh = w.nh, hmax = w.hmax, npad = w.npad, nh_pad = w.nh_pad;
  const int b_begin = std::max(block * kBlockRows, w.gt_rect.b0);
  const int b_end = std::min((block + 1) * kBlockRows, w.gt_rect.b1);
  const double* err = s->err.data();
  const double* valid = s->valid.data();
  const double* gu = s->gu.data();
  const double* gv = s->gv.data();
  const double* pu = s->pu.data();
  const double* pv = s->pv.data();
  int last_mask = -1;
  // Coverage counts of the current mask slot, kept out of memory until the slot changes: an
  // increment of s->mask_gt[last_mask] per pixel is a store-to-load chain through one address.
  uint64_t gt_here = 0, both_here = 0;
  auto add_coverage = [&]() SSME_ALWAYS_INLINE_LAMBDA {
    if (last_mask < 0) return;
    s->mask_gt[last_mask] += gt_here;
    s->mask_both[last_mask] += both_here;
    gt_here = both_here = 0;
  };
  // The fused pass needs one camera kind per mesh over the window and no per-pixel outputs.
  const bool fused =
      w.map == nullptr && w.gt_kind != ProjKind::kMixed && w.pred_kind != ProjKind::kMixed;
  const bool fixed_stride =
      w.gt_ring->stride() == kFixedStride && w.pred_ring->stride() == kFixedStride;
  PixelRun run;
  // Inlined into each clone: a plain lambda is compiled once, for the baseline target (and ran
  // the stage 7x slower).
  auto flush = [&]() SSME_ALWAYS_INLINE_LAMBDA {
    if (run.n == 0) return;
    if (fixed_stride) {
      if (w.in_front) {
        FusedRun<kFixedStride, true>(w, run, s, nh_pad);
      } else {
        FusedRun<kFixedStride, false>(w, run, s, nh_pad);
      }
    } else {
      FusedRun<0, false>(w, run, s, nh_pad);
    }
    run.n = 0;
  };
  for (int b = b_begin; b < b_end; ++b) {
    for (int a = w.gt_rect.a0; a < w.gt_rect.a1; ++a) {
      const size_t index = grid.Index(a, b);
      const size_t in_block = static_cast<size_t>(b - block * kBlockRows) * grid.cols + a;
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
        add_coverage();
        last_mask = -1;
        for (size_t i = 0; i < s->masks.size(); ++i) {
          if (s->masks[i] == mask) last_mask = static_cast<int>(i);
        }
        if (last_mask < 0) {
          last_mask = static_cast<int>(s->masks.size());
          s->masks.push_back(mask);
          s->mask_gt.push_back(0);
          s->mask_both.push_back(0);
          s->mask_sum.resize(s->mask_sum.size() + nh_pad, 0.0);
          s->mask_count.resize(s->mask_count.size() + nh_pad, 0.0);
        }
      }
      ++gt_here;
      if (!w.pred_present || !w.pred_rect.Contains(a, b)) continue;
      const RayHit& p = pred_rows[in_block];
      if (p.prim == kNoHit) continue;
      ++both_here;
      if (hmax == 0 || (mask == 0 && w.map == nullptr)) continue;

      if (fused) {
        if (run.n == kMaxRun || g.prim != run.gt_prim || p.prim != run.pred_prim ||
            last_mask != run.slot) {
          flush();
          run.gt_prim = g.prim;
          run.pred_prim = p.prim;
          run.slot = last_mask;
        }
        run.gb[0][run.n] = g.u;
        run.gb[1][run.n] = g.v;
        run.pb[0][run.n] = p.u;
        run.pb[1][run.n] = p.v;
        ++run.n;
        continue;
      }
      double* __restrict msum = &s->mask_sum[static_cast<size_t>(last_mask) * nh_pad];
      double* __restrict mcount = &s->mask_count[static_cast<size_t>(last_mask) * nh_pad];
      CarryAndProject(*w.gt_ring, gtri, g, w.base, npad, w.gt_kind, s->gu.data(), s->gv.data(),
                      s->gok.data());
      CarryAndProject(*w.pred_ring, w.pred_tris[p.prim], p, w.base, npad, w.pred_kind, s->pu.data(),
                      s->pv.data(), s->pok.data());
      CompareFlows(npad, gu, gv, s->gok.data(), pu, pv, s->pok.data(), w.pred_present_h,
                   s->err.data(), s->valid.data());
      const double gu0 = gu[0], gv0 = gv[0], pu0 = pu[0], pv0 = pv[0];
      // Masked lanes add exact zeros.
      for (int h = 0; h < npad; ++h) {
        msum[h] += err[h];
        mcount[h] += valid[h];
      }
      if (w.map != nullptr) {
        double total = 0, windows = 0;
        for (int h = 1; h <= hmax; ++h) {
          total += err[h];
          windows += valid[h];
        }
        w.map->windows[index] = static_cast<int>(windows);
        if (windows > 0) w.map->mean_epe[index] = static_cast<float>(total / windows);
        const int fh = w.flow_h;
        if (fh > 0 && valid[fh] != 0) {
          w.map->gt_flow[2 * index] = static_cast<float>(gu[fh] - gu0);
          w.map->gt_flow[2 * index + 1] = static_cast<float>(gv[fh] - gv0);
          w.map->pred_flow[2 * index] = static_cast<float>(pu[fh] - pu0);
          w.map->pred_flow[2 * index + 1] = static_cast<float>(pv[fh] - pv0);
        }
      }
    }
  }
  flush();
  add_coverage();
  for (size_t i = 0; i < s->masks.size(); ++i) {
    for (uint32_t m = s->masks[i]; m != 0; m &= m - 1) {
      part->gt[std::countr_zero(m)] += s->mask_gt[i];
      part->both[std::countr_zero(m)] += s->mask_both[i];
    }
  }
  for (size_t i = 0; i < s->masks.size(); ++i) {
    const double* msum = &s->mask_sum[i * nh_pad];
    const double* mcount = &s->mask_count[i * nh_pad];
    for (int h = 1; h <= nh; ++h) part->pixel_windows += static_cast<uint64_t>(mcount[h]);
    for (uint32_t m = s->masks[i]; m != 0; m &= m - 1) {
      const size_t r = std::countr_zero(m);
      for (int h = 1; h <= nh; ++h) {
        part->sum[r * nh + h - 1] += msum[h];
        part->count[r * nh + h - 1] += static_cast<uint64_t>(mcount[h]);
      }
    }
  }
}

// Throws for inputs the engine cannot evaluate (protocol 6.4: InputError for data, invalid_argument
// for options the caller validates).
void CheckSsmeInput(const SsmeInput& input, const SsmeOptions& options) {
  if (input.gt == nullptr || input.pred == nullptr) {
    throw std::invalid_argument("ComputeSsme: gt and pred sources are required");
  }
  const FrameSource& gt = *input.gt;
  const size_t num_frames = gt.NumFrames();
  if (input.pred->NumFrames() != num_frames) {
    throw InputError(fmt::format("prediction has {} frame slots, the GT sequence has {} frames",
                                 input.pred->NumFrames(), num_frames));
  }
  if (input.width <= 0 || input.height <= 0) {
    throw InputError(fmt::format("invalid evaluation image size {}x{}", input.width, input.height));
  }
  if (options.num_windows < 1) {
    throw std::invalid_argument("the number of windows N_H must be >= 1");
  }
  if (options.stride < 1) throw std::invalid_argument("the pixel stride must be >= 1");
  if (input.regions.size() > 32) throw InputError("at most 32 regions are supported");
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

// One ComputeSsme call: the sliding window of N_H + 1 frames of both meshes (MeshRing), their
// Embree scenes (TrackedScene), the per-block partial sums and the running sums over frames of
// the defined EPE_{t:t+h,r} (protocol 2.5-2.6). Run() evaluates frame after frame; every sum is
// reduced in a fixed order, so the result does not depend on the thread count.
class SsmeEvaluation {
 public:
  SsmeEvaluation(const SsmeInput& input, const SsmeOptions& options)
      : input_(input),
        options_(options),
        gt_(*input.gt),
        pred_(*input.pred),
        num_frames_(gt_.NumFrames()),
        num_regions_(static_cast<int>(input.regions.size())),
        region_bits_(num_regions_ == 32 ? 0xFFFFFFFFu : ((uint32_t{1} << num_regions_) - 1)),
        nh_(options.num_windows),
        // N_H + 1 live frames; at least kFixedSlots slots (see kFixedStride).
        slots_(std::max(nh_ + 1, kFixedSlots)),
        threads_(options.num_threads > 0 ? options.num_threads : omp_get_max_threads()),
        grid_(input.width, input.height, options.stride),
        gt_ring_(gt_, slots_, "GT"),
        pred_ring_(pred_, slots_, "prediction"),
        // Both rings may load at once unless they read one source object (its LoadFrame would
        // then run twice concurrently for the same frame).
        concurrent_halves_(threads_ > 1 && input.gt != input.pred),
        epe_sum_(static_cast<size_t>(num_regions_) * nh_, 0.0),
        epe_frames_(static_cast<size_t>(num_regions_) * nh_, 0),
        gt_pixels_(num_regions_, 0),
        both_pixels_(num_regions_, 0),
        scratches_(threads_,
                   ThreadScratch(PaddedWindows(nh_), static_cast<size_t>(kBlockRows) * grid_.cols)),
        partials_((grid_.rows + kBlockRows - 1) / kBlockRows) {
    for (BlockPartial& p : partials_) {
      p.sum.resize(static_cast<size_t>(num_regions_) * nh_);
      p.count.resize(static_cast<size_t>(num_regions_) * nh_);
      p.gt.resize(num_regions_);
      p.both.resize(num_regions_);
    }
  }

  SsmeSequenceResult Run() {
    for (size_t t = 0; t < num_frames_; ++t) {
      if (!pred_.HasFrame(t)) result_.missing_frames.push_back(t);
    }
    LoadFrames(0, std::min<size_t>(num_frames_, nh_ + 1));
    if (num_frames_ > 0 && input_.gt_vertex_regions.size() != gt_ring_.num_vertices()) {
      throw InputError(fmt::format("the GT topology labels {} vertices, the GT meshes have {}",
                                   input_.gt_vertex_regions.size(), gt_ring_.num_vertices()));
    }
    if (num_frames_ > 0) {
      gt_triangles_ =
          ClassifyGtTriangles(gt_.Triangles(), input_.gt_vertex_regions.data(), region_bits_);
    }
    // The Embree scene of each mesh follows it through the sequence, refitted frame to frame.
    TrackedScene gt_tracked(gt_.Triangles()), pred_tracked(pred_.Triangles());
    for (size_t t = 0; t < num_frames_; ++t) {
      // Slot of frame t - 1, no longer needed, takes frame t + N_H.
      if (t > 0 && t + nh_ < num_frames_) LoadFrames(t + nh_, t + nh_ + 1);
      EvaluateFrame(t, &gt_tracked, &pred_tracked);
    }
    for (int r = 0; r < num_regions_; ++r) {
      const size_t first = static_cast<size_t>(r) * nh_;
      result_.regions.push_back(SummarizeRegion(input_.regions[r], nh_, &epe_sum_[first],
                                                &epe_frames_[first], gt_pixels_[r], both_pixels_[r],
                                                options_.min_coverage));
    }
    return std::move(result_);
  }

 private:
  void LoadFrames(size_t begin, size_t end) {
    const auto clock = std::chrono::steady_clock::now();
    for (size_t f = begin; f < end; ++f) {
      BothHalves(
          concurrent_halves_, [&] { gt_ring_.Load(f); }, [&] { pred_ring_.Load(f); });
    }
    result_.timing.load += Seconds(clock);
  }

  // The error map of frame t if one is requested (protocol 2.11), else nullptr.
  ErrorMap* StartErrorMap(size_t t) {
    for (int frame : options_.error_map_frames) {
      if (frame < 0 || static_cast<size_t>(frame) != t) continue;
      ErrorMap& m = result_.error_maps.emplace_back();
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

  // Frame t: cast both meshes, carry the hits over the windows h = 1..min(N_H, F-1-t), compare
  // (ProcessBlock), then add the frame's EPEs to the sums.
  void EvaluateFrame(size_t t, TrackedScene* gt_tracked, TrackedScene* pred_tracked) {
    const int hmax = static_cast<int>(std::min<size_t>(nh_, num_frames_ - 1 - t));
    const int base = static_cast<int>(t % slots_);
    const bool pred_present = pred_ring_.Present(t);
    const ViewScene* gt_scene = nullptr;
    const ViewScene* pred_scene = nullptr;
    auto clock = std::chrono::steady_clock::now();
    BothHalves(
        threads_ > 1, [&] { gt_scene = &gt_tracked->Update(gt_ring_.view_float(t)); },
        [&] {
          if (pred_present) pred_scene = &pred_tracked->Update(pred_ring_.view_float(t));
        });
    result_.timing.build += Seconds(clock);
    // Before the cast: a frame with a map casts every predicted ray.
    ErrorMap* map = StartErrorMap(t);
    clock = std::chrono::steady_clock::now();
    const PairCast cast(CastTarget{gt_scene, &gt_ring_.camera(t), &gt_table_, nullptr},
                        CastTarget{pred_scene, &pred_ring_.camera(t), &pred_table_, nullptr}, grid_,
                        threads_, map != nullptr ? nullptr : gt_triangles_.in_region.data());
    const SampleRect gt_rect = cast.gt_rect();
    const int npad = PaddedWindows(hmax);
    std::vector<double> present_h(npad, 0.0);
    for (int h = 1; h <= hmax; ++h) present_h[h] = pred_ring_.Present(t + h) ? 1.0 : 0.0;
    const FrameWork work{
        .grid = &grid_,
        .gt_rect = gt_rect,
        .pred_rect = cast.pred_rect(),
        .pred_present = pred_present,
        .gt_tris = gt_.Triangles().data(),
        .pred_tris = pred_.Triangles().data(),
        .gt_ring = &gt_ring_,
        .pred_ring = &pred_ring_,
        .gt_kind = gt_ring_.WindowKind(base, hmax),
        .pred_kind = pred_ring_.WindowKind(base, hmax),
        .in_front = gt_ring_.InFront(base, npad) && pred_ring_.InFront(base, npad),
        .base = base,
        .hmax = hmax,
        .nh = nh_,
        .npad = npad,
        .nh_pad = PaddedWindows(nh_),
        .region_bits = region_bits_,
        .vertex_regions = input_.gt_vertex_regions.data(),
        .tri_regions = gt_triangles_.shared_mask.data(),
        .pred_present_h = present_h.data(),
        .map = map,
        .flow_h = map != nullptr && map->flow_h <= hmax ? map->flow_h : 0,
    };
    const int block_first = gt_rect.Empty() ? 0 : gt_rect.b0 / kBlockRows;
    const int block_last = gt_rect.Empty() ? 0 : (gt_rect.b1 + kBlockRows - 1) / kBlockRows;
    double cast_seconds = 0, evaluate_seconds = 0;
    CastAndCompareBlocks(cast, work, block_first, block_last, &cast_seconds, &evaluate_seconds);
    AddFrameEpe(block_first, block_last);
    const double loop = Seconds(clock);
    const double busy = cast_seconds + evaluate_seconds;
    const double cast_share = busy > 0 ? cast_seconds / busy : 0.5;
    result_.timing.cast += loop * cast_share;
    result_.timing.evaluate += loop * (1 - cast_share);
  }

  // A thread casts a block's rows into its own buffers and evaluates the block at once, while the
  // hits are in cache: frame-sized hit arrays cost the 2-thread cast ~10% in memory traffic
  // (bench_ssme). Each stage's time is summed over the threads; the caller splits the loop's wall
  // time between the stages in that ratio.
  void CastAndCompareBlocks(const PairCast& cast, const FrameWork& work, int block_first,
                            int block_last, double* cast_seconds_out,
                            double* evaluate_seconds_out) {
    uint64_t rays[2] = {0, 0};
    double cast_seconds = 0, evaluate_seconds = 0;
#pragma omp parallel num_threads(threads_) reduction(+ : rays[:2], cast_seconds, evaluate_seconds)
    {
      ThreadScratch& scratch = scratches_[omp_get_thread_num()];
      const PairCast::StreamsPtr streams = cast.NewStreams();
#pragma omp for schedule(dynamic, 1)
      for (int block = block_first; block < block_last; ++block) {
        const auto start = std::chrono::steady_clock::now();
        cast.CastRows(block * kBlockRows, (block + 1) * kBlockRows, streams.get(),
                      scratch.gt_rows.data(), scratch.pred_rows.data(), rays);
        const auto cast_end = std::chrono::steady_clock::now();
        ProcessBlock(work, block, scratch.gt_rows.data(), scratch.pred_rows.data(),
                     &partials_[block], &scratch);
        cast_seconds += std::chrono::duration<double>(cast_end - start).count();
        evaluate_seconds += Seconds(cast_end);
      }
    }
    result_.rays_cast += rays[0] + rays[1];
    *cast_seconds_out = cast_seconds;
    *evaluate_seconds_out = evaluate_seconds;
  }

  // Fixed-order reduction over the frame's blocks, then each defined EPE_{t:t+h,r} (a mean over
  // the frame's pixels, protocol 2.5) into the sums of the SSME_h means (protocol 2.6).
  void AddFrameEpe(int block_first, int block_last) {
    std::vector<double> sum(static_cast<size_t>(num_regions_) * nh_, 0.0);
    std::vector<uint64_t> count(static_cast<size_t>(num_regions_) * nh_, 0);
    for (int block = block_first; block < block_last; ++block) {
      const BlockPartial& part = partials_[block];
      for (size_t i = 0; i < sum.size(); ++i) {
        sum[i] += part.sum[i];
        count[i] += part.count[i];
      }
      for (int r = 0; r < num_regions_; ++r) {
        gt_pixels_[r] += part.gt[r];
        both_pixels_[r] += part.both[r];
      }
      result_.pixel_windows += part.pixel_windows;
    }
    for (size_t i = 0; i < sum.size(); ++i) {
      if (count[i] > 0) {
        epe_sum_[i] += sum[i] / static_cast<double>(count[i]);
        ++epe_frames_[i];
      }
    }
  }

  const SsmeInput& input_;
  const SsmeOptions& options_;
  const FrameSource& gt_;
  const FrameSource& pred_;
  const size_t num_frames_;
  const int num_regions_;
  const uint32_t region_bits_;
  const int nh_;
  const int slots_;
  const int threads_;
  const SampleGrid grid_;
  MeshRing gt_ring_, pred_ring_;
  const bool concurrent_halves_;
  GtTriangleRegions gt_triangles_;
  // [region * N_H + h - 1]: the sum over frames t of the defined EPE_{t:t+h,r}, and their count.
  std::vector<double> epe_sum_;
  std::vector<int> epe_frames_;
  std::vector<uint64_t> gt_pixels_, both_pixels_;  // coverage counts per region (protocol 2.8)
  RayTable gt_table_, pred_table_;
  std::vector<ThreadScratch> scratches_;
  std::vector<BlockPartial> partials_;
  SsmeSequenceResult result_;
};

}  // namespace

SsmeSequenceResult ComputeSsme(const SsmeInput& input, const SsmeOptions& options) {
  CheckSsmeInput(input, options);
  return SsmeEvaluation(input, options).Run();
}

}  // namespace ssme

#include "metrics/ssme.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>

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

enum class ProjKind : uint8_t { kPinhole, kPinholeDistorted, kOrtho, kMixed };

// Same expression as Distortion::Apply (core/camera.cc), inlined for the hot loop.
inline void Distort(const double* c, double x, double y, double* xd, double* yd) {
  const double k1 = c[0], k2 = c[1], p1 = c[2], p2 = c[3], k3 = c[4], k4 = c[5], k5 = c[6],
               k6 = c[7];
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  *xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  *yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
}

// The last N_H + 1 frames of one mesh, in view space (double, for carrying) and as float view
// vertices (for the Embree scene of the frame being evaluated). Positions are stored vertex-major
// over a doubled ring: frame f sits in slots f % S and f % S + S, so the frames t..t+N_H of one
// vertex are contiguous from slot t % S on (pixel-major carrying reads them in one sweep).
class MeshRing {
 public:
  MeshRing(const FrameSource& source, int num_slots, const char* what)
      : source_(source), what_(what), slots_(num_slots) {
    const auto& triangles = source.Triangles();
    for (const Triangle& tri : triangles) {
      for (uint32_t i : tri) max_index_ = std::max<int64_t>(max_index_, i);
    }
    present_.assign(2 * slots_, 0);
    kind_.assign(2 * slots_, ProjKind::kPinhole);
    fx_.assign(2 * slots_, 1);
    fy_.assign(2 * slots_, 1);
    cx_.assign(2 * slots_, 0);
    cy_.assign(2 * slots_, 0);
    dist_.assign(2 * slots_ * 8, 0);
    cameras_.resize(slots_);
    view_float_.resize(slots_);
  }

  size_t num_vertices() const { return num_vertices_; }
  int stride() const { return 2 * slots_; }

  // Loads frame t into its slot (or marks the slot empty for a missing frame).
  void Load(size_t t) {
    const int slot = static_cast<int>(t % slots_);
    if (!source_.HasFrame(t)) {
      present_[slot] = present_[slot + slots_] = 0;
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
      positions_.assign(num_vertices_ * 3 * 2 * slots_, 0.0);
    } else if (frame.vertices.size() != num_vertices_) {
      throw InputError(fmt::format("{} frame {}: {} vertices, but earlier frames have {}", what_,
                                   name, frame.vertices.size(), num_vertices_));
    }
    SetCamera(slot, frame.camera, name);
    std::vector<Eigen::Vector3f>& view = view_float_[slot];
    view.resize(num_vertices_);
    const int stride = 2 * slots_;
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
      double* p = &positions_[i * 3 * stride];
      for (int c = 0; c < 3; ++c) {
        p[c * stride + slot] = v[c];
        p[c * stride + slot + slots_] = v[c];
      }
    }
    present_[slot] = present_[slot + slots_] = 1;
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
    return &positions_[static_cast<size_t>(vertex) * 3 * 2 * slots_];
  }
  const uint8_t* present() const { return present_.data(); }
  const double* fx() const { return fx_.data(); }
  const double* fy() const { return fy_.data(); }
  const double* cx() const { return cx_.data(); }
  const double* cy() const { return cy_.data(); }
  const double* dist(int slot) const { return &dist_[slot * 8]; }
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
    for (int s : {slot, slot + slots_}) {
      kind_[s] = kind;
      fx_[s] = fx;
      fy_[s] = fy;
      cx_[s] = cx;
      cy_[s] = cy;
      std::copy(dist.begin(), dist.end(), dist_.begin() + s * 8);
    }
  }

  const FrameSource& source_;
  const char* what_;
  const int slots_;
  int64_t max_index_ = -1;
  size_t num_vertices_ = 0;
  std::vector<double> positions_;  // [vertex][coordinate][2 * slots]
  std::vector<uint8_t> present_;
  std::vector<ProjKind> kind_;
  std::vector<double> fx_, fy_, cx_, cy_, dist_;
  std::vector<Camera> cameras_;
  std::vector<std::vector<Eigen::Vector3f>> view_float_;
};

// Carries a hit (triangle, Embree (u, v)) over frames base..base+n of `ring` and projects it:
// x_h = proj_{C_{t+h}}(sum_k b_k V_{t+h}[tri_k]) for h = 0..n; ok[h] = it has a projection.
void CarryAndProject(const MeshRing& ring, const Triangle& tri, const RayHit& hit, int base, int n,
                     ProjKind kind, double* xs, double* ys, double* zs, double* us, double* vs,
                     uint8_t* ok) {
  const double b1 = hit.u, b2 = hit.v;
  const double b0 = 1.0 - b1 - b2;
  const int stride = ring.stride();
  const double* p0 = ring.positions(tri[0]) + base;
  const double* p1 = ring.positions(tri[1]) + base;
  const double* p2 = ring.positions(tri[2]) + base;
  for (int c = 0; c < 3; ++c) {
    double* out = c == 0 ? xs : (c == 1 ? ys : zs);
    const double* q0 = p0 + c * stride;
    const double* q1 = p1 + c * stride;
    const double* q2 = p2 + c * stride;
#pragma omp simd
    for (int h = 0; h <= n; ++h) out[h] = b0 * q0[h] + b1 * q1[h] + b2 * q2[h];
  }
  switch (kind) {
    case ProjKind::kPinhole: {
      const double* fx = ring.fx() + base;
      const double* fy = ring.fy() + base;
      const double* cx = ring.cx() + base;
      const double* cy = ring.cy() + base;
#pragma omp simd
      for (int h = 0; h <= n; ++h) {
        ok[h] = zs[h] > 0;
        const double z = zs[h] > 0 ? zs[h] : 1.0;
        us[h] = fx[h] * (xs[h] / z) + cx[h];
        vs[h] = fy[h] * (ys[h] / z) + cy[h];
      }
      break;
    }
    case ProjKind::kOrtho:
      for (int h = 0; h <= n; ++h) {
        ok[h] = 1;
        us[h] = xs[h];
        vs[h] = ys[h];
      }
      break;
    default:
      for (int h = 0; h <= n; ++h) {
        const int s = base + h;
        const ProjKind k = ring.kinds()[s];
        if (!ring.present()[s]) {
          ok[h] = 0;
          us[h] = vs[h] = 0;
        } else if (k == ProjKind::kOrtho) {
          ok[h] = 1;
          us[h] = xs[h];
          vs[h] = ys[h];
        } else if (!(zs[h] > 0)) {
          ok[h] = 0;
          us[h] = vs[h] = 0;
        } else {
          double x = xs[h] / zs[h], y = ys[h] / zs[h];
          if (k == ProjKind::kPinholeDistorted) Distort(ring.dist(s), x, y, &x, &y);
          ok[h] = 1;
          us[h] = ring.fx()[s] * x + ring.cx()[s];
          vs[h] = ring.fy()[s] * y + ring.cy()[s];
        }
      }
  }
}

// Per block of kBlockRows sample rows: sums of |f - f'| and counts per (region, h), and the
// coverage counts per region.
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

struct ThreadScratch {
  std::vector<double> gx, gy, gz, gu, gv, px, py, pz, pu, pv, err;
  std::vector<uint8_t> gok, pok;
  std::vector<uint32_t> valid;
  explicit ThreadScratch(int n)
      : gx(n),
        gy(n),
        gz(n),
        gu(n),
        gv(n),
        px(n),
        py(n),
        pz(n),
        pu(n),
        pv(n),
        err(n),
        gok(n),
        pok(n),
        valid(n) {}
};

}  // namespace

SsmeSequenceResult ComputeSsme(const SsmeInput& input, const SsmeOptions& options) {
  if (input.gt == nullptr || input.pred == nullptr) {
    throw std::invalid_argument("ComputeSsme: gt and pred sources are required");
  }
  const FrameSource& gt = *input.gt;
  const FrameSource& pred = *input.pred;
  const size_t num_frames = gt.NumFrames();
  if (pred.NumFrames() != num_frames) {
    throw InputError(fmt::format("prediction has {} frame slots, the GT sequence has {} frames",
                                 pred.NumFrames(), num_frames));
  }
  if (input.width <= 0 || input.height <= 0) {
    throw InputError(fmt::format("invalid evaluation image size {}x{}", input.width, input.height));
  }
  if (options.num_windows < 1) throw UsageError("the number of windows N_H must be >= 1");
  if (options.stride < 1) throw UsageError("the pixel stride must be >= 1");
  const int num_regions = static_cast<int>(input.regions.size());
  if (num_regions > 32) throw InputError("at most 32 regions are supported");
  const uint32_t region_bits = num_regions == 32 ? 0xFFFFFFFFu : ((uint32_t{1} << num_regions) - 1);
  for (size_t t = 0; t < num_frames; ++t) {
    if (!gt.HasFrame(t)) throw InputError(fmt::format("GT frame {} is missing", gt.FrameName(t)));
  }

  const int nh = options.num_windows;
  const int slots = nh + 1;
  const int threads = options.num_threads > 0 ? options.num_threads : omp_get_max_threads();
  const SampleGrid grid(input.width, input.height, options.stride);

  SsmeSequenceResult result;
  for (size_t t = 0; t < num_frames; ++t) {
    if (!pred.HasFrame(t)) result.missing_frames.push_back(t);
  }

  std::vector<double> epe_sum(static_cast<size_t>(num_regions) * nh, 0.0);
  std::vector<int> epe_frames(static_cast<size_t>(num_regions) * nh, 0);
  std::vector<uint64_t> gt_pixels(num_regions, 0), both_pixels(num_regions, 0);

  MeshRing gt_ring(gt, slots, "GT");
  MeshRing pred_ring(pred, slots, "prediction");
  const auto& gt_tris = gt.Triangles();
  const auto& pred_tris = pred.Triangles();

  std::vector<RayHit> gt_hits(grid.Size()), pred_hits(grid.Size());
  RayTable gt_table, pred_table;

  const int num_blocks = (grid.rows + kBlockRows - 1) / kBlockRows;
  std::vector<BlockPartial> partials(num_blocks);
  for (BlockPartial& p : partials) {
    p.sum.resize(static_cast<size_t>(num_regions) * nh);
    p.count.resize(static_cast<size_t>(num_regions) * nh);
    p.gt.resize(num_regions);
    p.both.resize(num_regions);
  }

  auto clock = std::chrono::steady_clock::now();
  for (size_t f = 0; f < std::min<size_t>(num_frames, slots); ++f) {
    gt_ring.Load(f);
    pred_ring.Load(f);
  }
  result.timing.load += Seconds(clock);
  if (num_frames > 0 && input.gt_vertex_regions.size() != gt_ring.num_vertices()) {
    throw InputError(fmt::format("the GT topology labels {} vertices, the GT meshes have {}",
                                 input.gt_vertex_regions.size(), gt_ring.num_vertices()));
  }
  const uint32_t* vertex_regions = input.gt_vertex_regions.data();

  for (size_t t = 0; t < num_frames; ++t) {
    if (t > 0 && t + nh < num_frames) {
      // Slot of frame t - 1, no longer needed, takes frame t + N_H.
      clock = std::chrono::steady_clock::now();
      gt_ring.Load(t + nh);
      pred_ring.Load(t + nh);
      result.timing.load += Seconds(clock);
    }
    const int hmax = static_cast<int>(std::min<size_t>(nh, num_frames - 1 - t));
    const int base = static_cast<int>(t % slots);

    SampleRect gt_rect, pred_rect;
    {
      clock = std::chrono::steady_clock::now();
      ViewScene scene(gt_ring.view_float(t), gt_tris);
      result.timing.build += Seconds(clock);
      clock = std::chrono::steady_clock::now();
      const CastStats stats =
          CastRays(scene, gt_ring.camera(t), grid, &gt_table, threads, &gt_hits);
      result.timing.cast += Seconds(clock);
      gt_rect = stats.rect;
      result.rays_cast += stats.rays;
    }
    const bool pred_present = pred_ring.Present(t);
    if (pred_present && !gt_rect.Empty()) {
      clock = std::chrono::steady_clock::now();
      ViewScene scene(pred_ring.view_float(t), pred_tris);
      result.timing.build += Seconds(clock);
      clock = std::chrono::steady_clock::now();
      const CastStats stats =
          CastRays(scene, pred_ring.camera(t), grid, &pred_table, threads, &pred_hits);
      result.timing.cast += Seconds(clock);
      pred_rect = stats.rect;
      result.rays_cast += stats.rays;
    }
    clock = std::chrono::steady_clock::now();

    const ProjKind gt_kind = gt_ring.WindowKind(base, hmax);
    const ProjKind pred_kind = pred_ring.WindowKind(base, hmax);
    const uint8_t* pred_present_slots = pred_ring.present() + base;

    // Error map of this frame, if requested.
    ErrorMap* map = nullptr;
    for (int frame : options.error_map_frames) {
      if (frame >= 0 && static_cast<size_t>(frame) == t) {
        ErrorMap& m = result.error_maps.emplace_back();
        m.frame = frame;
        m.width = grid.cols;
        m.height = grid.rows;
        m.mean_epe.assign(grid.Size(), std::numeric_limits<float>::quiet_NaN());
        m.windows.assign(grid.Size(), 0);
        if (options.flow_h >= 1 && options.flow_h <= nh) {
          m.flow_h = options.flow_h;
          m.gt_flow.assign(2 * grid.Size(), std::numeric_limits<float>::quiet_NaN());
          m.pred_flow.assign(2 * grid.Size(), std::numeric_limits<float>::quiet_NaN());
        }
        map = &m;
        break;
      }
    }
    const int flow_h = map != nullptr && map->flow_h <= hmax ? map->flow_h : 0;

    const int block_first = gt_rect.Empty() ? 0 : gt_rect.b0 / kBlockRows;
    const int block_last = gt_rect.Empty() ? 0 : (gt_rect.b1 + kBlockRows - 1) / kBlockRows;

#pragma omp parallel num_threads(threads)
    {
      ThreadScratch s(nh + 1);
#pragma omp for schedule(dynamic, 1)
      for (int block = block_first; block < block_last; ++block) {
        BlockPartial& part = partials[block];
        part.Reset();
        const int b_begin = std::max(block * kBlockRows, gt_rect.b0);
        const int b_end = std::min((block + 1) * kBlockRows, gt_rect.b1);
        for (int b = b_begin; b < b_end; ++b) {
          for (int a = gt_rect.a0; a < gt_rect.a1; ++a) {
            const size_t index = grid.Index(a, b);
            const RayHit& g = gt_hits[index];
            if (g.prim == kNoHit) continue;
            const Triangle& gtri = gt_tris[g.prim];
            // Region: the vertex with the largest weight, ties to the first (SPEC 2.4).
            const double w1 = g.u, w2 = g.v, w0 = 1.0 - w1 - w2;
            int k = 0;
            double wk = w0;
            if (w1 > wk) k = 1, wk = w1;
            if (w2 > wk) k = 2;
            const uint32_t mask = vertex_regions[gtri[k]] & region_bits;
            for (uint32_t m = mask; m != 0; m &= m - 1) ++part.gt[std::countr_zero(m)];
            if (!pred_present || !pred_rect.Contains(a, b)) continue;
            const RayHit& p = pred_hits[index];
            if (p.prim == kNoHit) continue;
            for (uint32_t m = mask; m != 0; m &= m - 1) ++part.both[std::countr_zero(m)];
            if (hmax == 0 || (mask == 0 && map == nullptr)) continue;

            CarryAndProject(gt_ring, gtri, g, base, hmax, gt_kind, s.gx.data(), s.gy.data(),
                            s.gz.data(), s.gu.data(), s.gv.data(), s.gok.data());
            CarryAndProject(pred_ring, pred_tris[p.prim], p, base, hmax, pred_kind, s.px.data(),
                            s.py.data(), s.pz.data(), s.pu.data(), s.pv.data(), s.pok.data());
            const double gu0 = s.gu[0], gv0 = s.gv[0], pu0 = s.pu[0], pv0 = s.pv[0];
            const bool ok0 = s.gok[0] && s.pok[0];
            uint32_t windows = 0;
#pragma omp simd reduction(+ : windows)
            for (int h = 1; h <= hmax; ++h) {
              const double ex = (s.pu[h] - pu0) - (s.gu[h] - gu0);
              const double ey = (s.pv[h] - pv0) - (s.gv[h] - gv0);
              const uint32_t valid = ok0 && s.gok[h] && s.pok[h] && pred_present_slots[h];
              const double e = std::sqrt(ex * ex + ey * ey);
              s.err[h] = valid ? e : 0.0;
              s.valid[h] = valid;
              windows += valid;
            }
            part.pixel_windows += windows;
            for (uint32_t m = mask; m != 0; m &= m - 1) {
              const int r = std::countr_zero(m);
              double* sum = &part.sum[static_cast<size_t>(r) * nh];
              uint64_t* count = &part.count[static_cast<size_t>(r) * nh];
              for (int h = 1; h <= hmax; ++h) {
                sum[h - 1] += s.err[h];
                count[h - 1] += s.valid[h];
              }
            }
            if (map != nullptr) {
              double total = 0;
              for (int h = 1; h <= hmax; ++h) total += s.err[h];
              map->windows[index] = static_cast<int>(windows);
              if (windows > 0) map->mean_epe[index] = static_cast<float>(total / windows);
              if (flow_h > 0 && s.valid[flow_h]) {
                map->gt_flow[2 * index] = static_cast<float>(s.gu[flow_h] - gu0);
                map->gt_flow[2 * index + 1] = static_cast<float>(s.gv[flow_h] - gv0);
                map->pred_flow[2 * index] = static_cast<float>(s.pu[flow_h] - pu0);
                map->pred_flow[2 * index + 1] = static_cast<float>(s.pv[flow_h] - pv0);
              }
            }
          }
        }
      }
    }

    // Fixed-order reduction over blocks, then EPE_{t:t+h,r} into the SSME_h means.
    std::vector<double> sum(static_cast<size_t>(num_regions) * nh, 0.0);
    std::vector<uint64_t> count(static_cast<size_t>(num_regions) * nh, 0);
    for (int block = block_first; block < block_last; ++block) {
      const BlockPartial& part = partials[block];
      for (size_t i = 0; i < sum.size(); ++i) {
        sum[i] += part.sum[i];
        count[i] += part.count[i];
      }
      for (int r = 0; r < num_regions; ++r) {
        gt_pixels[r] += part.gt[r];
        both_pixels[r] += part.both[r];
      }
      result.pixel_windows += part.pixel_windows;
    }
    result.timing.evaluate += Seconds(clock);
    for (size_t i = 0; i < sum.size(); ++i) {
      if (count[i] > 0) {
        epe_sum[i] += sum[i] / static_cast<double>(count[i]);
        ++epe_frames[i];
      }
    }
  }

  for (int r = 0; r < num_regions; ++r) {
    SsmeRegionResult& out = result.regions.emplace_back();
    out.name = input.regions[r].name;
    out.gt_pixels = gt_pixels[r];
    out.both_pixels = both_pixels[r];
    out.coverage = gt_pixels[r] > 0 ? static_cast<double>(both_pixels[r]) / gt_pixels[r] : 0.0;
    out.ssme_h.assign(nh, std::nullopt);
    out.frames_per_h.assign(nh, 0);
    std::vector<std::optional<double>> ssme_h(nh);
    double total = 0;
    int used = 0;
    for (int h = 0; h < nh; ++h) {
      const size_t i = static_cast<size_t>(r) * nh + h;
      out.frames_per_h[h] = epe_frames[i];
      if (epe_frames[i] > 0) {
        ssme_h[h] = epe_sum[i] / epe_frames[i];
        total += *ssme_h[h];
        ++used;
      }
    }
    if (!input.regions[r].declared_by_prediction) {
      out.null_reason = "not modelled by the prediction";
    } else if (gt_pixels[r] == 0) {
      out.null_reason = "no GT pixels in region";
    } else if (out.coverage < options.min_coverage) {
      out.null_reason =
          fmt::format("coverage {:.4f} below min_coverage {}", out.coverage, options.min_coverage);
    } else if (used == 0) {
      out.null_reason = "no window with a defined EPE";
    } else {
      out.ssme_h = ssme_h;
      out.windows_used = used;
      out.ssme = total / used;
    }
  }
  return result;
}

}  // namespace ssme

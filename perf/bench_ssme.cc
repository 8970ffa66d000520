// Performance of the SSME engine on a Multiface-scale synthetic sequence:
// a 1334 x 2048 image, a ~7300-vertex GT head (displaced ellipsoidal cap filling most of the
// image), a ~5000-vertex prediction on a different triangulation with slightly wrong shape and
// motion, 150 frames, N_H = 30. Frames are generated on demand (a FrameSource), so the peak RSS
// shows the engine's own memory; --frames 600 shows that it does not grow with the sequence.
// --entries M evaluates M predictions of the sequence in one ComputeSsmeShared pass (a benchmark
// run scores M method entries on each GT sequence): the prediction above and M - 1 copies of it
// with small, distinct errors of shape and motion.

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <omp.h>
#include <pmmintrin.h>
#include <sys/resource.h>
#include <xmmintrin.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "core/thread_policy.h"
#include "metrics/raycast.h"
#include "metrics/ssme.h"

namespace ssme {
namespace {

constexpr int kWidth = 1334, kHeight = 2048;
constexpr double kPi = 3.14159265358979323846;

PinholeCamera MultifaceLikeCamera() {
  PinholeCamera c;
  c.fx = c.fy = 5000;  // px; the head (~1 m away) fills most of the portrait image
  c.cx = 666.5;
  c.cy = 1023.5;
  return c;
}

struct HeadModel {
  int nu, nw;           // grid of the cap parameters
  double bump;          // displacement amplitude (relative)
  double yaw_amp, lag;  // motion parameters (the prediction's are slightly off)
  std::vector<Triangle> triangles;
  std::vector<Eigen::Vector2d> params;  // (azimuth u, elevation w) per vertex

  HeadModel(int nu_, int nw_, double bump_, double yaw_amp_, double lag_)
      : nu(nu_), nw(nw_), bump(bump_), yaw_amp(yaw_amp_), lag(lag_) {
    const double umax = 80 * kPi / 180, wmax = 75 * kPi / 180;
    for (int j = 0; j < nw; ++j) {
      for (int i = 0; i < nu; ++i) {
        params.emplace_back(-umax + 2 * umax * i / (nu - 1), -wmax + 2 * wmax * j / (nw - 1));
      }
    }
    for (int j = 0; j + 1 < nw; ++j) {
      for (int i = 0; i + 1 < nu; ++i) {
        const uint32_t a = j * nu + i, b = a + 1, c = a + nu, d = c + 1;
        triangles.push_back({a, b, d});
        triangles.push_back({a, d, c});
      }
    }
  }

  // Head-centred surface point at frame t (mm), then rigid head motion and the camera offset.
  // The terms that do not depend on t are computed once per vertex (Precompute): the source then
  // costs about what reading a frame from disk does, and the same doubles come out.
  struct Rest {
    Eigen::Vector3d x;  // head-centred point without the mouth motion
    double mouth;       // weight of the mouth motion
  };
  Rest RestPoint(const Eigen::Vector2d& p) const {
    const double u = p.x(), w = p.y();
    const double r = 1 + bump * std::sin(5 * u) * std::cos(4 * w);
    return {Eigen::Vector3d(110 * r * std::cos(w) * std::sin(u), -165 * r * std::sin(w),
                            -100 * r * std::cos(w) * std::cos(u)),
            std::exp(-(u * u) / 0.15 - (w + 0.45) * (w + 0.45) / 0.03)};
  }
  void Precompute() {
    rest.clear();
    for (const auto& p : params) rest.push_back(RestPoint(p));
  }
  // The vertices of frame t.
  std::vector<Eigen::Vector3f> Frame(double t) const {
    // Non-rigid: a "mouth" that opens and closes once per second.
    const double mouth_amp = 6 * std::sin(2 * kPi * (t - lag) / 30);
    const double yaw = yaw_amp * std::sin(2 * kPi * (t - lag) / 90);
    const double pitch = 0.08 * std::sin(2 * kPi * (t - lag) / 70);
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d offset(8 * std::sin(2 * kPi * t / 120), 5 * std::sin(2 * kPi * t / 80),
                                 1000 + 15 * std::sin(2 * kPi * t / 100));
    std::vector<Eigen::Vector3f> vertices;
    vertices.reserve(rest.size());
    for (const Rest& r : rest) {
      Eigen::Vector3d x = r.x;
      x.y() += mouth_amp * r.mouth;
      vertices.push_back((R * x + offset).cast<float>());
    }
    return vertices;
  }
  std::vector<Rest> rest;  // per vertex, from Precompute()
};

class ProceduralSource : public FrameSource {
 public:
  ProceduralSource(const HeadModel& model, size_t frames) : model_(model), frames_(frames) {}
  size_t NumFrames() const override { return frames_; }
  bool HasFrame(size_t t) const override { return t < frames_; }
  MeshFrame LoadFrame(size_t t) const override {
    MeshFrame f;
    f.camera = MultifaceLikeCamera();
    f.vertices = model_.Frame(static_cast<double>(t));
    return f;
  }
  const std::vector<Triangle>& Triangles() const override { return model_.triangles; }
  std::string FrameName(size_t t) const override { return fmt::format("{:06d}", t); }

 private:
  const HeadModel& model_;
  size_t frames_;
};

// User + system CPU seconds of the process so far (the machine is shared: wall time alone
// says little).
double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// VmHWM of /proc/self/status: the process's peak resident set, in MiB (0 if unreadable).
double PeakRssMiB() {
  std::FILE* status = std::fopen("/proc/self/status", "r");
  if (status == nullptr) return 0;
  char line[256];
  double kib = 0;
  while (std::fgets(line, sizeof line, status) != nullptr) {
    if (std::sscanf(line, "VmHWM: %lf kB", &kib) == 1) break;
  }
  std::fclose(status);
  return kib / 1024.0;
}

// What limits the ray-cast stage (--embree-only): the engine's rays of every frame cast with the
// engine's calls (rtcIntersectNM, four 16-ray SOA packets per 8x8 tile, coherent flag, OpenMP
// over rows of tiles, FTZ/DAZ) and the least other work any caller needs: a tile's rays are
// written into the packets (direction, tfar, geomID; the other fields once) and the hits are not
// read. Which samples get a predicted ray (those where the GT hit, in the prediction's rect:
// every GT triangle is in a region here) is found before the clock starts. The rest of the engine's
// stage is its own work: choosing the rays and storing the hits.
struct EmbreeAlone {
  uint64_t rays = 0;
  double seconds = 0;
};
std::optional<EmbreeAlone> CastWithEmbreeAlone(const HeadModel& gt_model,
                                               const HeadModel& pred_model, int frames, int stride,
                                               int num_threads) {
  const SampleGrid grid(kWidth, kHeight, stride);
  const PinholeCamera camera = MultifaceLikeCamera();
  const Camera cam(camera);
  constexpr int kTile = 8;
  struct Tile {
    int a0, b0, a1, b1;  // the GT rays: samples [a0, a1) x [b0, b1)
    uint64_t pred;       // the predicted rays: bit 8 (b - b0) + (a - a0)
  };
  std::vector<Tile> tiles;
  std::vector<int> row_begin;  // first tile of each row of tiles
  std::vector<RayHit> gt_band(kTile * grid.cols), pred_band(kTile * grid.cols);
  std::vector<float> dx(grid.cols), dy(grid.rows);
  for (int a = 0; a < grid.cols; ++a)
    dx[a] = static_cast<float>((grid.U(a) - camera.cx) / camera.fx);
  for (int b = 0; b < grid.rows; ++b)
    dy[b] = static_cast<float>((grid.V(b) - camera.cy) / camera.fy);
  EmbreeAlone out;
  for (int t = 0; t < frames; ++t) {
    auto view = [&](const HeadModel& m) {  // as the engine's MeshRing makes them
      std::vector<Eigen::Vector3f> v = m.Frame(t);
      for (auto& x : v) x = ToView(cam, x.cast<double>()).cast<float>();
      return v;
    };
    const ViewScene gs(view(gt_model), gt_model.triangles);
    const ViewScene ps(view(pred_model), pred_model.triangles);
    // The engine's rays, band by band (no frame-sized arrays: the peak RSS stays the engine's).
    const PairCast cast(CastTarget{&gs, &cam, nullptr, nullptr},
                        CastTarget{&ps, &cam, nullptr, nullptr}, grid, 1);
    const SampleRect& gr = cast.gt_rect();
    const SampleRect& pr = cast.pred_rect();
    const PairCast::StreamsPtr streams = cast.NewStreams();
    uint64_t engine_rays[2] = {0, 0};
    tiles.clear();
    row_begin.clear();
    uint64_t rays = 0;
    for (int tb = gr.b0; tb < gr.b1; tb += kTile) {
      cast.CastRows(tb, tb + kTile, streams.get(), gt_band.data(), pred_band.data(), engine_rays);
      row_begin.push_back(static_cast<int>(tiles.size()));
      const int eb = std::min(tb + kTile, gr.b1);
      for (int ta = gr.a0; ta < gr.a1; ta += kTile) {
        const int ea = std::min(ta + kTile, gr.a1);
        Tile tile{ta, tb, ea, eb, 0};
        for (int b = tb; b < eb; ++b) {
          for (int a = ta; a < ea; ++a) {
            if (pr.Contains(a, b) && gt_band[(b - tb) * grid.cols + a].prim != kNoHit) {
              tile.pred |= uint64_t{1} << ((b - tb) * kTile + (a - ta));
            }
          }
        }
        rays += (ea - ta) * (eb - tb) + std::popcount(tile.pred);
        tiles.push_back(tile);
      }
    }
    row_begin.push_back(static_cast<int>(tiles.size()));
    if (rays != engine_rays[0] + engine_rays[1]) {
      fmt::print(stderr, "--embree-only: frame {} has {} rays, the engine cast {}\n", t, rays,
                 engine_rays[0] + engine_rays[1]);
      return std::nullopt;
    }
    RTCScene gscene = static_cast<RTCScene>(gs.handle());
    RTCScene pscene = static_cast<RTCScene>(ps.handle());
    const auto start = std::chrono::steady_clock::now();
    const int rows = static_cast<int>(row_begin.size()) - 1;
#pragma omp parallel num_threads(num_threads)
    {
      const unsigned int csr = _mm_getcsr();
      _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
      _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      constexpr float kInf = std::numeric_limits<float>::infinity();
      RTCRayHit16 packets[4];  // sample (a0 + i % 8, b0 + i / 8) in lane i % 16 of packet i / 16
      for (RTCRayHit16& p : packets) {
        for (int j = 0; j < 16; ++j) {
          p.ray.org_x[j] = p.ray.org_y[j] = p.ray.org_z[j] = 0.0f;
          p.ray.dir_z[j] = 1.0f;
          p.ray.tnear[j] = p.ray.time[j] = 0.0f;
          p.ray.mask[j] = 0xFFFFFFFFu;
          p.ray.id[j] = static_cast<unsigned>(j);
          p.ray.flags[j] = 0;
          p.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
        }
      }
      // Queues the tile's samples whose bit is set (inactive lanes: tfar < tnear) and casts them.
      auto cast = [&](RTCScene scene, const Tile& tile, uint64_t bits) {
        for (int i = 0; i < kTile * kTile; ++i) {
          RTCRayHit16& p = packets[i / 16];
          const int a = tile.a0 + i % kTile, b = tile.b0 + i / kTile;
          const bool ray = a < tile.a1 && b < tile.b1 && ((bits >> i) & 1) != 0;
          p.ray.dir_x[i % 16] = ray ? dx[a] : 0.0f;
          p.ray.dir_y[i % 16] = ray ? dy[b] : 0.0f;
          p.ray.tfar[i % 16] = ray ? kInf : -kInf;
          p.hit.geomID[i % 16] = RTC_INVALID_GEOMETRY_ID;
        }
        const unsigned m = static_cast<unsigned>((63 - std::countl_zero(bits)) / 16 + 1);
        rtcIntersectNM(scene, &context, reinterpret_cast<RTCRayHitN*>(packets), 16, m,
                       sizeof(RTCRayHit16));
      };
#pragma omp for schedule(dynamic, 1)
      for (int row = 0; row < rows; ++row) {
        for (int i = row_begin[row]; i < row_begin[row + 1]; ++i) {
          const Tile& tile = tiles[i];
          cast(gscene, tile, ~uint64_t{0});
          if (tile.pred != 0) cast(pscene, tile, tile.pred);
        }
      }
      _mm_setcsr(csr);
    }
    out.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.rays += rays;
  }
  return out;
}

// Per frame, the hits of one mesh's scene as the SSME makes it (TrackedScene: mostly refitted)
// against those of a fresh build: how many samples differ, and how far apart (mm) the surface
// points of differing hits are (infinite if one of them is a miss).
void CheckRefit(const char* name, const HeadModel& model, int frames, int num_threads) {
  const SampleGrid grid(kWidth, kHeight, 1);
  const Camera cam(MultifaceLikeCamera());
  TrackedScene tracked(model.triangles);
  uint64_t hits = 0, differ = 0;
  double worst = 0;
  for (int t = 0; t < frames; ++t) {
    std::vector<Eigen::Vector3f> v = model.Frame(t);
    for (auto& x : v) x = ToView(cam, x.cast<double>()).cast<float>();
    const ViewScene& a = tracked.Update(v);
    const ViewScene b(v, model.triangles);
    std::vector<RayHit> ha(grid.Size()), hb(grid.Size());
    RayTable t1, t2;
    CastRays(a, cam, grid, &t1, num_threads, &ha);
    CastRays(b, cam, grid, &t2, num_threads, &hb);
    auto point = [&](const RayHit& h) {
      const Triangle& tri = model.triangles[h.prim];
      return ((1.0 - h.u - h.v) * v[tri[0]].cast<double>() + h.u * v[tri[1]].cast<double>() +
              h.v * v[tri[2]].cast<double>())
          .eval();
    };
    for (size_t i = 0; i < ha.size(); ++i) {
      hits += ha[i].prim != kNoHit;
      if (ha[i].prim == hb[i].prim && ha[i].u == hb[i].u && ha[i].v == hb[i].v) continue;
      ++differ;
      if (ha[i].prim == kNoHit || hb[i].prim == kNoHit) {
        worst = INFINITY;
        continue;
      }
      worst = std::max(worst, (point(ha[i]) - point(hb[i])).norm());
      if (differ <= 4) {
        fmt::print("  {} frame {} sample {}: triangle {} (u {}, v {}), fresh build: {} ({}, {})\n",
                   name, t, i, ha[i].prim, ha[i].u, ha[i].v, hb[i].prim, hb[i].u, hb[i].v);
      }
    }
  }
  fmt::print(
      "{}: {} frames, {} builds and {} refits, {} hits, {} differ from fresh builds, "
      "surface points <= {:.3g} mm apart\n",
      name, frames, tracked.builds(), tracked.refits(), hits, differ, worst);
}

}  // namespace
}  // namespace ssme

int main(int argc, char** argv) {
  using namespace ssme;
  UsePassiveOpenMpWaitPolicy(argv);  // as ssme_eval does (core/thread_policy.h)
  CLI::App app{"SSME engine benchmark (synthetic Multiface-scale sequence)"};
  int frames = 150, windows = 30, stride = 1;
  std::vector<int> threads = {1, 2};
  app.add_option("--frames", frames, "sequence length (600 to check that RSS does not grow)");
  app.add_option("--windows", windows, "N_H");
  app.add_option("--stride", stride, "pixel stride");
  app.add_option("--threads", threads, "thread counts to run, in order");
  int entries = 1;
  app.add_option("--entries", entries,
                 "predictions evaluated against the GT in one shared pass: the benchmark's "
                 "prediction and M - 1 copies of it with small, distinct errors")
      ->check(CLI::PositiveNumber);
  bool embree_only = false;
  app.add_flag("--embree-only", embree_only,
               "after each run, time Embree alone on the run's rays (what limits the ray-cast "
               "stage; one entry only)");
  int repeat = 1;
  app.add_option("--repeat", repeat,
                 "run the thread counts this many times, in turn, then print each count's "
                 "min / median / max (the VM's speed drifts by up to 30%)")
      ->check(CLI::PositiveNumber);
  bool check_refit = false;
  app.add_flag("--check-refit", check_refit,
               "instead of timing: per frame, compare the hits of the refitted scenes the SSME "
               "casts against those of fresh builds");
  CLI11_PARSE(app, argc, argv);
  if (embree_only && entries != 1) {
    fmt::print(stderr, "--embree-only times the rays of one prediction: use it with --entries 1\n");
    return 2;
  }

  HeadModel gt_model(73, 100, 0.03, 0.20, 0.0);  // 7300 vertices, 14256 triangles
  // 5000 vertices, other triangulation; entry k > 0 has slightly other shape and motion errors.
  std::vector<HeadModel> pred_models;
  for (int k = 0; k < entries; ++k) {
    pred_models.emplace_back(50, 100, 0.025 + 0.001 * k, 0.19 - 0.002 * k, 0.3 + 0.05 * k);
  }
  gt_model.Precompute();
  for (HeadModel& m : pred_models) m.Precompute();
  const HeadModel& pred_model = pred_models[0];
  if (check_refit) {
    CheckRefit("GT", gt_model, frames, 2);
    CheckRefit("prediction", pred_model, frames, 2);
    return 0;
  }
  const ProceduralSource gt(gt_model, frames);
  std::vector<ProceduralSource> preds;
  for (const HeadModel& m : pred_models) preds.emplace_back(m, frames);

  const std::vector<SsmeRegionInput> regions = {
      {"face", true}, {"eyes", true}, {"nose", true}, {"mouth", true}, {"ears", true}};
  std::vector<SsmePrediction> predictions;
  for (const ProceduralSource& p : preds) predictions.push_back({&p, regions});
  std::vector<uint32_t> gt_vertex_regions;
  for (const auto& p : gt_model.params) {
    const double u = p.x(), w = p.y();
    uint32_t mask = 1;
    if (std::abs(u) > 0.2 && std::abs(u) < 0.6 && w > 0.2 && w < 0.45) mask |= 2;
    if (std::abs(u) < 0.2 && w > -0.2 && w < 0.3) mask |= 4;
    if (std::abs(u) < 0.5 && w > -0.6 && w < -0.3) mask |= 8;
    if (std::abs(u) > 1.2) mask |= 16;
    gt_vertex_regions.push_back(mask);
  }
  fmt::print(
      "image {}x{}, stride {}, GT {} vertices / {} triangles, {} prediction(s) of {} / {}, "
      "{} frames, N_H = {}\n",
      kWidth, kHeight, stride, gt_model.params.size(), gt_model.triangles.size(), entries,
      pred_model.params.size(), pred_model.triangles.size(), frames, windows);
  std::vector<SsmeSequenceResult> first;
  struct Figures {
    std::vector<double> wall, cast, evaluate;  // s, M rays/s, G pixel-windows/s
  };
  std::vector<Figures> figures(threads.size());
  for (int rep = 0; rep < repeat; ++rep) {
    for (size_t run = 0; run < threads.size(); ++run) {
      SsmeOptions options;
      options.num_windows = windows;
      options.stride = stride;
      options.num_threads = threads[run];
      const double cpu_start = CpuSeconds();
      const auto start = std::chrono::steady_clock::now();
      const std::vector<SsmeSequenceResult> results =
          ComputeSsmeShared(gt, predictions, kWidth, kHeight, gt_vertex_regions, options);
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double cpu = CpuSeconds() - cpu_start;
      // The rays given to Embree: the GT's once, each prediction's; the pixel-windows of all.
      const SsmeSequenceResult& result = results[0];
      uint64_t rays = result.gt_rays_cast, pixel_windows = 0;
      for (const SsmeSequenceResult& r : results) {
        rays += r.rays_cast - r.gt_rays_cast;
        pixel_windows += r.pixel_windows;
      }
      fmt::print(
          "entries {}, threads {}: wall {:.3f} s ({:.3f} s per entry), {:.1f} M rays ({:.1f} M "
          "rays/s), {:.3f} G pixel-windows ({:.3f} G/s), peak RSS {:.1f} MiB\n",
          entries, threads[run], wall, wall / entries, rays * 1e-6, rays * 1e-6 / wall,
          pixel_windows * 1e-9, pixel_windows * 1e-9 / wall, PeakRssMiB());
      fmt::print("  cpu {:.3f} s: {:.1f} M rays per cpu-s, {:.3f} G pixel-windows per cpu-s\n", cpu,
                 rays * 1e-6 / cpu, pixel_windows * 1e-9 / cpu);
      fmt::print(
          "  time: load {:.3f} s, scene build {:.3f} s, ray cast {:.3f} s, carry+compare "
          "{:.3f} s\n",
          result.timing.load, result.timing.build, result.timing.cast, result.timing.evaluate);
      // The throughput figures: each stage's work over that stage's wall time.
      const double cast_rate = rays * 1e-6 / result.timing.cast;
      const double evaluate_rate = pixel_windows * 1e-9 / result.timing.evaluate;
      fmt::print("  stages: ray cast {:.1f} M rays/s, carry+compare {:.3f} G pixel-windows/s\n",
                 cast_rate, evaluate_rate);
      figures[run].wall.push_back(wall);
      figures[run].cast.push_back(cast_rate);
      figures[run].evaluate.push_back(evaluate_rate);
      if (!result.regions.empty()) {  // every vertex is in "face" (above)
        fmt::print("  GT hits {:.1f} M, both hit {:.1f} M, of {:.1f} M rays\n",
                   result.regions[0].gt_pixels * 1e-6, result.regions[0].both_pixels * 1e-6,
                   result.rays_cast * 1e-6);
      }
      for (const auto& r : result.regions) {
        fmt::print("  {:6s} ssme {} coverage {:.4f} ssme_1 {} ssme_30 {}\n", r.name,
                   r.ssme ? fmt::format("{:.6f}", *r.ssme) : "null", r.coverage,
                   r.ssme_h.front() ? fmt::format("{:.6f}", *r.ssme_h.front()) : "null",
                   r.ssme_h.back() ? fmt::format("{:.6f}", *r.ssme_h.back()) : "null");
      }
      if (results.size() > 1) {
        std::string line;
        for (size_t m = 1; m < results.size(); ++m) {
          const auto& face = results[m].regions[0].ssme;
          line += face ? fmt::format(" {:.6f}", *face) : std::string(" null");
        }
        fmt::print("  face ssme of entries 1..{}:{}\n", results.size() - 1, line);
      }
      if (embree_only) {
        // Right after the run (the VM's speed drifts over minutes); it needs less memory than the
        // engine, so the peak RSS of later runs stays the engine's.
        const std::optional<EmbreeAlone> alone =
            CastWithEmbreeAlone(gt_model, pred_model, frames, stride, threads[run]);
        if (!alone) return 1;
        fmt::print(
            "  Embree alone on the same {:.1f} M rays: {:.3f} s, {:.1f} M rays/s (the ray-cast "
            "stage ran at {:.0f}% of that rate)\n",
            alone->rays * 1e-6, alone->seconds, alone->rays * 1e-6 / alone->seconds,
            100 * alone->seconds / result.timing.cast);
      }
      if (rep == 0 && run == 0) {
        first = results;
      } else {
        bool same = true;
        for (size_t m = 0; same && m < results.size(); ++m) {
          same = first[m].regions.size() == results[m].regions.size();
          for (size_t i = 0; same && i < results[m].regions.size(); ++i) {
            same = first[m].regions[i].ssme_h == results[m].regions[i].ssme_h &&
                   first[m].regions[i].both_pixels == results[m].regions[i].both_pixels;
          }
        }
        fmt::print("  bit-identical to the first run: {}\n", same ? "yes" : "NO");
        if (!same) return 1;
      }
    }
  }
  if (repeat > 1) {
    auto spread = [](std::vector<double> x) {  // min / median / max
      std::sort(x.begin(), x.end());
      const size_t n = x.size();
      const double median = n % 2 == 1 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
      return std::array<double, 3>{x.front(), median, x.back()};
    };
    for (size_t run = 0; run < threads.size(); ++run) {
      const Figures& f = figures[run];
      const auto w = spread(f.wall), c = spread(f.cast), e = spread(f.evaluate);
      fmt::print(
          "entries {}, threads {}, {} runs (min / median / max): wall {:.3f} / {:.3f} / {:.3f} s "
          "({:.3f} / {:.3f} / {:.3f} s per entry), ray cast {:.1f} / {:.1f} / {:.1f} M rays/s, "
          "carry+compare {:.3f} / {:.3f} / {:.3f} G pixel-windows/s\n",
          entries, threads[run], f.wall.size(), w[0], w[1], w[2], w[0] / entries, w[1] / entries,
          w[2] / entries, c[0], c[1], c[2], e[0], e[1], e[2]);
      // The README's targets are for this configuration: 2 threads, one entry, the whole sequence
      // at full resolution.
      if (threads[run] == 2 && entries == 1 && frames == 150 && windows == 30 && stride == 1) {
        auto count = [](const std::vector<double>& x, auto meets) {
          return std::count_if(x.begin(), x.end(), meets);
        };
        fmt::print(
            "  targets met: wall <= 10 s in {} of {}, ray cast >= 100 M rays/s in {}, "
            "carry+compare >= 1 G pixel-windows/s in {}\n",
            count(f.wall, [](double x) { return x <= 10.0; }), f.wall.size(),
            count(f.cast, [](double x) { return x >= 100.0; }),
            count(f.evaluate, [](double x) { return x >= 1.0; }));
      }
      // The SSME part of the full benchmark (the paper's Table 2: 86 sequences x 15 entries) at
      // this median cost per entry; a run evaluates a sequence's entries in passes of up to 16
      // (protocol 6.9), so --entries near 15 is the estimate's basis. CD is not included.
      if (frames == 150 && windows == 30 && stride == 1) {
        fmt::print("  projected SSME of the full benchmark (86 x 15 pairs): {:.2f} h\n",
                   86 * 15 * (w[1] / entries) / 3600);
      }
    }
  }
  return 0;
}

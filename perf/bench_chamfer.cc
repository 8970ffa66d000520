// bench_chamfer: the scan-to-mesh distance of one frame (protocol 3) at Multiface scale, on one
// core: 7306 GT vertices (UV ellipsoid with a nose) against a ~10k-triangle prediction of the same
// shape in another tessellation, smoothly deformed by up to 1 mm and moved by a similarity, with
// keypoints from the nearest vertices of each tessellation (so the keypoint fit is a few mm off).
// Full ICP (similarity, tolerance 1e-4, cap 200) over the "face" region; statistics of "face" and
// "ears" (outside the alignment set). Prints the median and
// minimum thread CPU time per frame over several runs, the ICP iterations and the split into
// fixed and per-iteration cost. Target: <= 20 ms. Then the same frame with one predicted vertex
// 1e6 to 1e38 mm away. Target: <= 2x the clean frame.

#include <fmt/format.h>
#include <omp.h>
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <optional>
#include <vector>

#include "core/sequence.h"
#include "core/topology.h"
#include "metrics/chamfer.h"
#include "metrics/closest_point.h"

namespace {

using ssme::Triangle;
using V = Eigen::Vector3d;

struct Mesh {
  std::vector<V> directions;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Triangle> triangles;
};

// UV sphere: (rings - 1) * segments + 2 vertices, 2 * segments * (rings - 1) triangles.
Mesh UvSphere(int rings, int segments) {
  Mesh m;
  m.directions.push_back({0, 1, 0});
  for (int i = 1; i < rings; ++i) {
    const double th = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * M_PI * j / segments;
      m.directions.push_back(
          {std::sin(th) * std::sin(ph), std::cos(th), std::sin(th) * std::cos(ph)});
    }
  }
  m.directions.push_back({0, -1, 0});
  const uint32_t south = m.directions.size() - 1;
  auto ring = [&](int i, int j) { return uint32_t(1 + (i - 1) * segments + (j % segments)); };
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  for (int j = 0; j < segments; ++j) {
    m.triangles.push_back({south, ring(rings - 1, j + 1), ring(rings - 1, j)});
  }
  return m;
}

// Ellipsoid with an elongated nose and two eye sockets (the shape of
// tests/metrics/chamfer_test.cc), plus an optional smooth deformation of amplitude `deform` mm.
V Head(const V& u, double deform) {
  double relief = 0;
  if (u.z() > 0) {
    const V eye_r = V(-0.35, 0.3, 0.89).normalized(), eye_l = V(0.35, 0.3, 0.89).normalized();
    const double ax = std::atan2(u.x(), u.z()), ay = std::atan2(u.y(), u.z());
    relief = 18 * std::exp(-(ax * ax / (2 * 0.12 * 0.12) + ay * ay / (2 * 0.3 * 0.3))) -
             8 * std::exp(-(u - eye_r).squaredNorm() / (2 * 0.1 * 0.1)) -
             8 * std::exp(-(u - eye_l).squaredNorm() / (2 * 0.1 * 0.1));
  }
  const double wobble = deform * std::sin(5 * u.x()) * std::cos(4 * u.y());
  return 80 * V(1, 1.25, 0.9).cwiseProduct(u) + (relief + wobble) * u;
}

ssme::Topology MakeTopology(const Mesh& m) {
  ssme::Topology t;
  t.name = "bench";
  t.num_vertices = m.directions.size();
  // The alignment set "face" (the front of the head) and, outside it, "ears": only the GT
  // vertices of evaluated regions get distances (metrics/chamfer.h), so a face-only bench would
  // skip every post-ICP query.
  t.region_names = {"face", "ears"};
  t.region_vertices = {{}, {}};
  for (uint32_t i = 0; i < m.directions.size(); ++i) {
    if (m.directions[i].z() > 0.3) t.region_vertices[0].push_back(i);
    if (std::abs(m.directions[i].x()) > 0.92) t.region_vertices[1].push_back(i);
  }
  const double xy[7][2] = {{-0.5, 0.3}, {-0.15, 0.3},   {0.15, 0.3},  {0.5, 0.3},
                           {0, -0.15},  {-0.25, -0.45}, {0.25, -0.45}};
  for (auto& p : xy) {
    const V d(p[0], p[1], std::sqrt(1 - p[0] * p[0] - p[1] * p[1]));
    uint32_t best = 0;
    for (uint32_t i = 0; i < m.directions.size(); ++i) {
      if (m.directions[i].dot(d) > m.directions[best].dot(d)) best = i;
    }
    ssme::SurfacePoint sp;
    sp.vertices = {best, best, best};
    t.keypoints7.push_back(sp);
  }
  return t;
}

// CPU time of the calling thread: the machine is shared, so wall time includes waiting for a
// core; everything runs on this thread (OpenMP and TBB limited to 1 thread).
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double ProcessCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Timing {
  double median = 0, min = 0, process_median = 0;
};

// Runs the frame `runs` times; per-run thread and process CPU times.
Timing TimeFrame(const ssme::CdInput& input, const ssme::CdOptions& options, int runs,
                 ssme::CdSequenceResult* result) {
  std::vector<double> thread_ms, process_ms;
  for (int run = 0; run < runs; ++run) {
    const double p0 = ProcessCpuMs(), t0 = ThreadCpuMs();
    *result = ssme::ComputeCdSequence(input, options);
    thread_ms.push_back(ThreadCpuMs() - t0);
    process_ms.push_back(ProcessCpuMs() - p0);
  }
  std::sort(thread_ms.begin(), thread_ms.end());
  std::sort(process_ms.begin(), process_ms.end());
  return {thread_ms[thread_ms.size() / 2], thread_ms.front(), process_ms[process_ms.size() / 2]};
}

// The benchmark's CD input: statistics of "face" (the alignment set) and "ears" (outside it).
ssme::CdInput BenchInput(const ssme::FrameSource& gt, const ssme::FrameSource& pred,
                         const ssme::Topology& gt_topo, const ssme::Topology& pred_topo) {
  ssme::CdInput input;
  input.gt = &gt;
  input.pred = &pred;
  input.gt_topology = &gt_topo;
  input.pred_topology = &pred_topo;
  input.regions = {"face", "ears"};
  return input;
}

// --sequence: `frames` frames, the prediction of frame t turned by 1 mrad t about its axis, CD
// on every frame with 1 and then 2 threads (wall time, as a run spends it); the results of the two
// must be the same bits.
int TimeSequence(const Mesh& gt, const Mesh& pred, const ssme::Sim3d& move,
                 const ssme::Topology& gt_topo, const ssme::Topology& pred_topo, int frames) {
  std::vector<std::optional<ssme::MeshFrame>> gt_frames(frames), pred_frames(frames);
  for (int t = 0; t < frames; ++t) {
    gt_frames[t].emplace();
    gt_frames[t]->vertices = gt.vertices;
    ssme::Sim3d turn = move;
    turn.rotation = move.rotation * Eigen::AngleAxisd(1e-3 * t, V(0, 1, 0)).toRotationMatrix();
    pred_frames[t].emplace();
    for (const V& u : pred.directions)
      pred_frames[t]->vertices.push_back((turn * Head(u, 1.0)).cast<float>());
  }
  const ssme::InMemoryFrameSource gt_source(gt.triangles, gt_frames);
  const ssme::InMemoryFrameSource pred_source(pred.triangles, pred_frames);
  const ssme::CdInput input = BenchInput(gt_source, pred_source, gt_topo, pred_topo);
  fmt::print("bench_chamfer --sequence: {} frames of {} GT vertices vs {} predicted triangles\n",
             frames, gt.vertices.size(), pred.triangles.size());
  std::optional<ssme::CdSequenceResult> first;
  double one_thread_s = 0;
  for (int threads : {1, 2}) {
    ssme::CdOptions options;
    options.num_threads = threads;
    const auto start = std::chrono::steady_clock::now();
    const ssme::CdSequenceResult result = ssme::ComputeCdSequence(input, options);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (threads == 1) one_thread_s = wall;
    int iterations = 0;
    for (const ssme::CdFrameResult& f : result.frames) iterations += f.iterations;
    fmt::print(
        "threads {}: wall {:.3f} s, {:.2f} ms per frame ({:.2f}x the 1-thread run), {} ICP "
        "iterations, face CD mean {:.9f} mm\n",
        threads, wall, 1e3 * wall / frames, one_thread_s / wall, iterations,
        result.regions[0].cd->mean);
    if (!first) {
      first = result;
    } else {
      const bool same = first->regions[0].cd->mean == result.regions[0].cd->mean &&
                        first->regions[0].cd->median == result.regions[0].cd->median &&
                        first->regions[1].cd->mean == result.regions[1].cd->mean;
      fmt::print("  bit-identical to 1 thread: {}\n", same ? "yes" : "NO");
      if (!same) return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench_chamfer: the CD of one frame (protocol 3) at Multiface scale on one core; prints the "
      "median and minimum thread CPU time, the ICP iterations and the fixed / per-iteration "
      "cost"};
  int max_iterations = 200, runs = 15;
  app.add_option("max_iterations", max_iterations, "ICP re-estimation cap (protocol 3.3)")
      ->capture_default_str();
  app.add_option("runs", runs, "timed runs")->check(CLI::PositiveNumber)->capture_default_str();
  int sequence = 0;
  app.add_option("--sequence", sequence,
                 "instead: the CD of a sequence of this many frames (the prediction turning a "
                 "little from frame to frame) on 1 and 2 threads, in wall time")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  std::optional<tbb::global_control> one_thread;
  if (sequence == 0) {
    omp_set_num_threads(1);
    one_thread.emplace(tbb::global_control::max_allowed_parallelism, 1);
  }

  Mesh gt = UvSphere(84, 88);
  for (const V& u : gt.directions) gt.vertices.push_back(Head(u, 0).cast<float>());
  Mesh pred = UvSphere(70, 72);
  ssme::Sim3d move;
  move.scale = 1.07;
  move.rotation = Eigen::AngleAxisd(0.6, V(1, 2, 3).normalized()).toRotationMatrix();
  move.translation = V(30, -20, 500);
  for (const V& u : pred.directions) pred.vertices.push_back((move * Head(u, 1.0)).cast<float>());
  const ssme::Topology gt_topo = MakeTopology(gt), pred_topo = MakeTopology(pred);

  std::vector<std::optional<ssme::MeshFrame>> gt_frames(1), pred_frames(1);
  gt_frames[0].emplace();
  gt_frames[0]->vertices = gt.vertices;
  pred_frames[0].emplace();
  pred_frames[0]->vertices = pred.vertices;
  const ssme::InMemoryFrameSource gt_source(gt.triangles, gt_frames);
  const ssme::InMemoryFrameSource pred_source(pred.triangles, pred_frames);
  const ssme::CdInput input = BenchInput(gt_source, pred_source, gt_topo, pred_topo);
  ssme::CdOptions options;
  options.num_threads = 1;
  options.max_iterations = max_iterations;

  if (sequence > 0) return TimeSequence(gt, pred, move, gt_topo, pred_topo, sequence);

  fmt::print(
      "bench_chamfer: {} GT vertices ({} in the alignment set \"face\", {} in \"ears\"), "
      "prediction {} vertices / {} triangles, 1 thread, {} runs\n",
      gt.vertices.size(), gt_topo.region_vertices[0].size(), gt_topo.region_vertices[1].size(),
      pred.vertices.size(), pred.triangles.size(), runs);
  ssme::CdSequenceResult result;
  const Timing full = TimeFrame(input, options, runs, &result);
  const ssme::CdFrameResult& f = result.frames.at(0);
  fmt::print(
      "ICP iterations {} (converged {}), final msd {:.9g} mm^2, face CD mean {:.9f} mm, "
      "scale {:.9f} (expected {:.9f})\n",
      f.iterations, f.converged, f.final_msd, result.regions[0].cd->mean, f.gt_from_pred.scale,
      1 / move.scale);
  // The fixed cost: the same frame without re-estimation (keypoint fit, index build, the first
  // ICP query pass, the distances of the other GT vertices); the rest is per re-estimation.
  ssme::CdOptions no_icp = options;
  no_icp.max_iterations = 0;
  ssme::CdSequenceResult fixed_result;
  const Timing fixed = TimeFrame(input, no_icp, runs, &fixed_result);
  // Parts of the fixed cost: the index build and one pass of plain queries over all GT vertices.
  {
    std::vector<V> pv, gv;
    for (const auto& v : pred.vertices) pv.push_back(v.cast<double>());
    for (const auto& v : gt.vertices) gv.push_back(f.gt_from_pred.Inverse() * v.cast<double>());
    const double t0 = ThreadCpuMs();
    const ssme::ClosestPointIndex index(pv, pred.triangles);
    const double t1 = ThreadCpuMs();
    double sum = 0;
    for (const V& g : gv) sum += index.Query(g).distance;
    const double t2 = ThreadCpuMs();
    fmt::print("index build {:.2f} ms; {} plain queries {:.2f} ms ({:.0f} ns each)\n", t1 - t0,
               gv.size(), t2 - t1, (t2 - t1) * 1e6 / gv.size());
    if (!(sum >= 0)) return 1;
  }
  const double per_iteration = f.iterations > 0 ? (full.median - fixed.median) / f.iterations : 0;
  fmt::print(
      "split (thread CPU, medians): fixed {:.2f} ms + {} iterations x {:.3f} ms = {:.2f} ms\n",
      fixed.median, f.iterations, per_iteration, fixed.median + f.iterations * per_iteration);
  fmt::print(
      "ms per frame (thread CPU): median {:.2f}, min {:.2f} (process CPU median {:.2f}); target "
      "<= 20\n",
      full.median, full.min, full.process_median);

  // One predicted vertex far away (a broken prediction): the cost of a frame must not grow with
  // how far (target <= 2x the clean frame). The vertex is the back pole, far from the keypoints.
  for (const double far : {1e6, 1e12, 1e24, 1e38}) {
    std::vector<std::optional<ssme::MeshFrame>> broken(1);
    broken[0].emplace();
    broken[0]->vertices = pred.vertices;
    broken[0]->vertices.back() = Eigen::Vector3f::Constant(static_cast<float>(far));
    const ssme::InMemoryFrameSource broken_source(pred.triangles, broken);
    ssme::CdInput broken_input = input;
    broken_input.pred = &broken_source;
    ssme::CdSequenceResult broken_result;
    const Timing outlier = TimeFrame(broken_input, options, std::max(1, runs / 5), &broken_result);
    fmt::print(
        "one predicted vertex at ({:g}, {:g}, {:g}) mm: {:.2f} ms per frame ({:.2f}x the clean "
        "frame), face CD mean {:.9f} mm; target <= 2x\n",
        far, far, far, outlier.median, outlier.median / full.median,
        broken_result.regions[0].cd->mean);
  }
  return 0;
}

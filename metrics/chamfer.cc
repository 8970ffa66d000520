#include "metrics/chamfer.h"

#include <fmt/format.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <optional>
#include <stdexcept>

#include "core/error.h"
#include "metrics/closest_point.h"

namespace ssme {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

int ThreadCount(const CdOptions& options) {
  return options.num_threads > 0 ? options.num_threads : omp_get_max_threads();
}

std::vector<Eigen::Vector3d> ToDouble(const std::vector<Eigen::Vector3f>& v) {
  std::vector<Eigen::Vector3d> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = v[i].cast<double>();
  return out;
}

std::vector<Eigen::Vector3d> EvaluateKeypoints(const Topology& topology,
                                               const std::vector<Eigen::Vector3f>& vertices,
                                               const std::string& what,
                                               const std::string& frame_name) {
  if (topology.keypoints7.size() != kNumKeypoints) {
    throw InputError(
        fmt::format("frame {}: the {} topology '{}' has {} keypoints7 entries, the CD "
                    "alignment needs {}",
                    frame_name, what, topology.name, topology.keypoints7.size(), kNumKeypoints));
  }
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < kNumKeypoints; ++k) {
    for (uint32_t v : topology.keypoints7[k].vertices) {
      if (v >= vertices.size()) {
        throw InputError(
            fmt::format("frame {}: {} keypoint {} uses vertex {} but the mesh has {} "
                        "vertices",
                        frame_name, what, k, v, vertices.size()));
      }
    }
    points.push_back(topology.keypoints7[k].Evaluate(vertices));
  }
  return points;
}

// Per-vertex closest points of GT points on T(P), via the query T^{-1}(g) on P (header).
struct Matches {
  std::vector<double> distance;                      // in GT units
  std::vector<Eigen::Vector3d> point;                // on T(P), GT frame
  std::vector<uint32_t> triangle;                    // of P
  std::vector<ClosestPointIndex::NearCache> caches;  // per point, for the ICP loop
};

// hint_radius: without the cache, a point within that distance (GT units) of the previous one of
// its chunk seeds its search with the previous answer (exact either way; it saves the KD-tree
// seed). The caches are seeded by the KD-tree: a looser seed makes larger balls that cost more
// over the ICP loop than the seed saves.
void QueryMatches(const ClosestPointIndex& index, const Sim3d& gt_from_pred,
                  const std::vector<Eigen::Vector3d>& gt, const std::vector<uint32_t>& ids,
                  bool cached, double hint_radius, int threads, Matches* m) {
  constexpr int kChunk = 256;
  const Sim3d pred_from_gt = gt_from_pred.Inverse();
  const int n = static_cast<int>(ids.size());
  m->distance.resize(n);
  m->point.resize(n);
  m->triangle.resize(n);
  if (cached) m->caches.resize(n);
#pragma omp parallel for schedule(dynamic, kChunk) num_threads(threads)
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& g = gt[ids[i]];
    const Eigen::Vector3d x = pred_from_gt * g;
    // m->triangle[i - 1] was written by this thread (same chunk).
    const bool hint = !cached && i % kChunk != 0 && (g - gt[ids[i - 1]]).norm() <= hint_radius;
    const ClosestPoint c = cached ? index.QueryNear(x, &m->caches[i])
                           : hint ? index.Query(x, m->triangle[i - 1])
                                  : index.Query(x);
    m->distance[i] = gt_from_pred.scale * c.distance;
    m->point[i] = gt_from_pred * c.point;
    m->triangle[i] = c.triangle;
  }
}

double MeanSquared(const std::vector<double>& d) {
  double sum = 0;
  for (double x : d) sum += x * x;
  return sum / static_cast<double>(d.size());
}

std::vector<Eigen::Vector3d> AreaWeightedNormals(const std::vector<Eigen::Vector3d>& v,
                                                 const std::vector<Triangle>& triangles) {
  std::vector<Eigen::Vector3d> n(v.size(), Eigen::Vector3d::Zero());
  for (const Triangle& t : triangles) {
    const Eigen::Vector3d c = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    for (uint32_t k : t) n[k] += c;
  }
  return n;
}

// Everything one evaluated frame contributes to the sequence statistics.
struct FrameOutcome {
  CdFrameResult result;
  std::vector<double> distances;       // per GT vertex
  std::vector<double> normal_deg;      // per GT vertex, NaN where left out
  std::vector<double> pred_distances;  // per predicted vertex used by a triangle
  std::vector<uint32_t> pred_masks;    // their GT region masks
};

struct SequenceContext {
  const CdInput* input;
  const CdOptions* options;
  std::vector<uint32_t> region_masks;      // GT vertex -> region bits
  std::vector<uint32_t> alignment_region;  // vertex ids of "region:<name>", if that form
  // reported[v] != 0: GT vertex v belongs to an evaluated region, whose distances protocol 3.4
  // pools (ids past the end: none). The others are only queried in the export frame; elsewhere they
  // stay NaN.
  std::vector<char> reported;
  bool now_crop = false;
};

// The frame's meshes against their topologies (InputError naming the frame).
void CheckFrameMeshes(const CdInput& in, const std::string& name, const MeshFrame& gt_frame,
                      const MeshFrame& pred_frame) {
  const std::vector<Triangle>& pred_triangles = in.pred->Triangles();
  ValidateMesh(TriangleMesh{gt_frame.vertices, in.gt->Triangles(), {}}, "GT frame " + name);
  ValidateMesh(TriangleMesh{pred_frame.vertices, pred_triangles, {}}, "predicted frame " + name);
  if (in.gt_topology->num_vertices != 0 &&
      gt_frame.vertices.size() != in.gt_topology->num_vertices) {
    throw InputError(fmt::format("GT frame {}: {} vertices, the GT topology '{}' has {}", name,
                                 gt_frame.vertices.size(), in.gt_topology->name,
                                 in.gt_topology->num_vertices));
  }
  if (in.pred_topology->num_vertices != 0 &&
      pred_frame.vertices.size() != in.pred_topology->num_vertices) {
    throw InputError(fmt::format(
        "predicted frame {}: {} vertices, the prediction topology '{}' "
        "has {}",
        name, pred_frame.vertices.size(), in.pred_topology->name, in.pred_topology->num_vertices));
  }
  if (pred_triangles.empty()) {
    throw InputError(fmt::format("predicted frame {}: the prediction has no triangles", name));
  }
}

// The GT vertex ids ICP aligns (protocol 3.3, 3.7): a GT region, or the NoW crop of the frame.
std::vector<uint32_t> AlignmentSet(const SequenceContext& ctx, const std::string& name,
                                   const MeshFrame& gt_frame) {
  const CdInput& in = *ctx.input;
  std::vector<uint32_t> align_ids;
  if (ctx.now_crop) {
    align_ids = NowCropVertices(gt_frame.vertices,
                                EvaluateKeypoints(*in.gt_topology, gt_frame.vertices, "GT", name));
  } else {
    align_ids = ctx.alignment_region;
    for (uint32_t v : align_ids) {
      if (v >= gt_frame.vertices.size()) {
        throw InputError(fmt::format("GT frame {}: alignment-set vertex {} but the mesh has {}",
                                     name, v, gt_frame.vertices.size()));
      }
    }
  }
  if (align_ids.empty()) {
    throw InputError(fmt::format("frame {}: the CD alignment set '{}' is empty", name,
                                 ctx.options->alignment_set));
  }
  return align_ids;
}

// Protocol 3.2: the predicted keypoints onto the GT keypoints (identity in mode none).
Sim3d KeypointAlignment(const CdInput& in, const CdOptions& opt, const std::string& name,
                        const MeshFrame& gt_frame, const MeshFrame& pred_frame) {
  if (opt.alignment == CdAlignment::kNone) return Sim3d{};
  const auto pk = EvaluateKeypoints(*in.pred_topology, pred_frame.vertices, "predicted", name);
  const auto gk = EvaluateKeypoints(*in.gt_topology, gt_frame.vertices, "GT", name);
  return EstimateSimilarity(pk, gk, opt.alignment == CdAlignment::kSimilarity,
                            fmt::format("frame {}: keypoint alignment", name))
      .target_from_source;
}

// Protocol 3.3 (stopping rule in the header): refines r->gt_from_pred from the keypoint fit and
// records iterations, convergence and the final msd; `m` ends with the matches of the final T.
void RefineByIcp(const ClosestPointIndex& index, const CdOptions& opt, const std::string& name,
                 const std::vector<Eigen::Vector3d>& gt, const std::vector<uint32_t>& align_ids,
                 double hint_radius, int threads, CdFrameResult* r, Matches* m) {
  Sim3d T = r->gt_from_pred;
  QueryMatches(index, T, gt, align_ids, true, hint_radius, threads, m);
  double msd = MeanSquared(m->distance);
  if (opt.alignment == CdAlignment::kNone) {
    r->converged = true;
  } else {
    std::vector<Eigen::Vector3d> align_gt(align_ids.size());
    for (size_t i = 0; i < align_ids.size(); ++i) align_gt[i] = gt[align_ids[i]];
    const bool with_scale = opt.alignment == CdAlignment::kSimilarity;
    std::optional<SimilarityTarget> target;  // the alignment set, for every re-estimation
    for (int k = 1; k <= opt.max_iterations; ++k) {
      if (!target) target.emplace(align_gt, fmt::format("frame {}: ICP", name));
      const Sim3d delta = EstimateSimilarity(m->point, *target, with_scale,
                                             fmt::format("frame {}: ICP iteration {}", name, k))
                              .target_from_source;
      T = delta * T;
      QueryMatches(index, T, gt, align_ids, true, hint_radius, threads, m);
      const double next = MeanSquared(m->distance);
      r->iterations = k;
      const bool stop = msd - next <= opt.tolerance * msd;
      msd = next;
      if (stop) {
        r->converged = true;
        break;
      }
    }
  }
  r->gt_from_pred = T;
  r->final_msd = msd;
}

// Seeding a closest-point query from the previous point pays off for mesh neighbours (vertex
// orders are mostly spatially coherent): within twice the mean GT edge length.
double SeedHintRadius(const std::vector<Eigen::Vector3d>& gt,
                      const std::vector<Triangle>& gt_triangles) {
  double edge_sum = 0;
  for (const Triangle& tri : gt_triangles) {
    for (int k = 0; k < 3; ++k) edge_sum += (gt[tri[k]] - gt[tri[(k + 1) % 3]]).norm();
  }
  return 2 * edge_sum / (3.0 * std::max<size_t>(gt_triangles.size(), 1));
}

// Optional: the angle between each queried GT vertex's normal and the normal of its closest
// aligned predicted triangle, degrees (NaN where left out).
std::vector<double> NormalErrorsDeg(const ClosestPointIndex& index, const Sim3d& T,
                                    const std::vector<Eigen::Vector3d>& gt,
                                    const std::vector<Triangle>& gt_triangles,
                                    const std::vector<Triangle>& pred_triangles,
                                    const std::vector<uint32_t>& triangle_of,
                                    const std::vector<char>& done) {
  const std::vector<Eigen::Vector3d> gt_normals = AreaWeightedNormals(gt, gt_triangles);
  const std::vector<Eigen::Vector3d>& pv = index.Vertices();
  std::vector<double> normal_deg(gt.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t i = 0; i < gt.size(); ++i) {
    if (!done[i]) continue;  // not queried: not reported
    const Triangle& tri = pred_triangles[triangle_of[i]];
    // A positive scale keeps directions: the normal of T(P) is R n.
    const Eigen::Vector3d np =
        T.rotation * (pv[tri[1]] - pv[tri[0]]).cross(pv[tri[2]] - pv[tri[0]]);
    const Eigen::Vector3d& ng = gt_normals[i];
    if (!(np.squaredNorm() > 0) || !(ng.squaredNorm() > 0)) continue;
    normal_deg[i] = std::atan2(ng.cross(np).norm(), std::abs(ng.dot(np))) * kRadToDeg;
  }
  return normal_deg;
}

// Optional, the other direction: each predicted vertex used by a triangle, aligned, to the GT
// surface, with the GT regions of its closest GT vertex.
void PredictionToGtDistances(const SequenceContext& ctx, const ClosestPointIndex& index,
                             const Sim3d& T, const std::vector<Eigen::Vector3d>& gt,
                             const std::vector<Triangle>& gt_triangles,
                             const std::vector<Triangle>& pred_triangles, size_t num_pred_vertices,
                             int threads, FrameOutcome* out) {
  const ClosestPointIndex gt_index(gt, gt_triangles);
  std::vector<char> used(num_pred_vertices, 0);
  for (const Triangle& tri : pred_triangles) {
    for (uint32_t v : tri) used[v] = 1;
  }
  std::vector<uint32_t> ids;
  for (uint32_t v = 0; v < used.size(); ++v) {
    if (used[v]) ids.push_back(v);
  }
  const int n = static_cast<int>(ids.size());
  out->pred_distances.resize(n);
  out->pred_masks.resize(n);
  const std::vector<Eigen::Vector3d>& pv = index.Vertices();
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
  for (int j = 0; j < n; ++j) {
    const ClosestPoint c = gt_index.Query(T * pv[ids[j]]);
    const Triangle& tri = gt_triangles[c.triangle];
    int best = 0;
    for (int k = 1; k < 3; ++k) {
      if (c.bary[k] > c.bary[best]) best = k;
    }
    out->pred_distances[j] = c.distance;
    out->pred_masks[j] = tri[best] < ctx.region_masks.size() ? ctx.region_masks[tri[best]] : 0;
  }
}

// One evaluated frame (protocol 3.1-3.4): keypoint alignment, ICP, then the distances of the GT
// vertices of the evaluated regions (every vertex in the export frame) to the aligned surface.
FrameOutcome EvaluateFrame(const SequenceContext& ctx, size_t t, int threads) {
  const CdInput& in = *ctx.input;
  const CdOptions& opt = *ctx.options;
  const std::string name = in.gt->FrameName(t);
  const MeshFrame gt_frame = in.gt->LoadFrame(t);
  const MeshFrame pred_frame = in.pred->LoadFrame(t);
  const std::vector<Triangle>& gt_triangles = in.gt->Triangles();
  const std::vector<Triangle>& pred_triangles = in.pred->Triangles();
  CheckFrameMeshes(in, name, gt_frame, pred_frame);
  const std::vector<Eigen::Vector3d> gt = ToDouble(gt_frame.vertices);
  const std::vector<uint32_t> align_ids = AlignmentSet(ctx, name, gt_frame);

  FrameOutcome out;
  CdFrameResult& r = out.result;
  r.frame = static_cast<int>(t);
  r.frame_name = name;
  r.alignment_size = align_ids.size();
  r.gt_from_pred = KeypointAlignment(in, opt, name, gt_frame, pred_frame);

  const ClosestPointIndex index(ToDouble(pred_frame.vertices), pred_triangles);
  const double hint_radius = SeedHintRadius(gt, gt_triangles);
  Matches m;
  RefineByIcp(index, opt, name, gt, align_ids, hint_radius, threads, &r, &m);
  const Sim3d& T = r.gt_from_pred;

  // Distances of the reported GT vertices (the alignment set's are those of the last ICP query).
  out.distances.assign(gt.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<uint32_t> triangle_of(gt.size(), 0);
  std::vector<char> done(gt.size(), 0);
  for (size_t i = 0; i < align_ids.size(); ++i) {
    out.distances[align_ids[i]] = m.distance[i];
    triangle_of[align_ids[i]] = m.triangle[i];
    done[align_ids[i]] = 1;
  }
  const bool export_all = in.export_frame == static_cast<int>(t);
  std::vector<uint32_t> rest;
  for (uint32_t i = 0; i < gt.size(); ++i) {
    const bool wanted = export_all || (i < ctx.reported.size() && ctx.reported[i] != 0);
    if (!done[i] && wanted) rest.push_back(i);
  }
  Matches mr;
  QueryMatches(index, T, gt, rest, false, hint_radius, threads, &mr);
  for (size_t i = 0; i < rest.size(); ++i) {
    out.distances[rest[i]] = mr.distance[i];
    triangle_of[rest[i]] = mr.triangle[i];
    done[rest[i]] = 1;
  }

  if (opt.normal_error) {
    out.normal_deg = NormalErrorsDeg(index, T, gt, gt_triangles, pred_triangles, triangle_of, done);
  }
  if (opt.symmetric) {
    PredictionToGtDistances(ctx, index, T, gt, gt_triangles, pred_triangles,
                            pred_frame.vertices.size(), threads, &out);
  }
  if (export_all) r.distances.assign(out.distances.begin(), out.distances.end());
  return out;
}

CdStats PooledStats(std::vector<double> values) {
  CdStats s;
  s.count = values.size();
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  double sq = 0;
  for (double v : values) sq += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(sq / static_cast<double>(values.size()));
  const size_t half = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + half, values.end());
  const double upper = values[half];
  if (values.size() % 2 == 1) {
    s.median = upper;
  } else {
    const double lower = *std::max_element(values.begin(), values.begin() + half);
    s.median = 0.5 * (lower + upper);
  }
  return s;
}

}  // namespace

std::vector<uint32_t> NowCropVertices(const std::vector<Eigen::Vector3f>& gt_vertices,
                                      const std::vector<Eigen::Vector3d>& L) {
  if (L.size() != kNumKeypoints) {
    throw InputError(fmt::format("NoW crop: {} keypoints, {} needed", L.size(), kNumKeypoints));
  }
  const Eigen::Vector3d eyes_inner = 0.5 * (L[1] + L[2]);
  const Eigen::Vector3d centre = L[4] + 0.3 * (eyes_inner - L[4]);
  const double radius = 1.4 * ((L[0] - L[3]).norm() + (eyes_inner - L[4]).norm()) / 2;
  std::vector<uint32_t> ids;
  for (uint32_t i = 0; i < gt_vertices.size(); ++i) {
    if ((gt_vertices[i].cast<double>() - centre).norm() <= radius) ids.push_back(i);
  }
  return ids;
}

CdSequenceResult ComputeCdSequence(const CdInput& input, const CdOptions& options) {
  if (input.gt == nullptr || input.pred == nullptr || input.gt_topology == nullptr ||
      input.pred_topology == nullptr) {
    throw std::invalid_argument("ComputeCdSequence: gt, pred and both topologies are required");
  }
  if (options.frame_step < 1) {
    throw std::invalid_argument(fmt::format("CD frame step {} must be >= 1", options.frame_step));
  }
  if (options.max_iterations < 0 || !(options.tolerance >= 0)) {
    throw std::invalid_argument(
        fmt::format("CD ICP options: max_iterations {} must be >= 0 and tolerance {} "
                    ">= 0",
                    options.max_iterations, options.tolerance));
  }
  if (input.gt->NumFrames() != input.pred->NumFrames()) {
    throw InputError(fmt::format("CD: the GT has {} frames but the prediction {} frame slots",
                                 input.gt->NumFrames(), input.pred->NumFrames()));
  }
  const Topology& gt_topo = *input.gt_topology;
  SequenceContext ctx;
  ctx.input = &input;
  ctx.options = &options;
  ctx.region_masks = gt_topo.VertexRegionMasks();
  const std::string& set = options.alignment_set;
  if (set == "now_crop") {
    ctx.now_crop = true;
  } else if (set.rfind("region:", 0) == 0) {
    const std::string region = set.substr(7);
    const int r = gt_topo.RegionIndex(region);
    if (r < 0) {
      throw InputError(fmt::format("CD alignment set '{}': the GT topology '{}' has no region '{}'",
                                   set, gt_topo.name, region));
    }
    ctx.alignment_region = gt_topo.region_vertices[r];
    std::sort(ctx.alignment_region.begin(), ctx.alignment_region.end());
    ctx.alignment_region.erase(
        std::unique(ctx.alignment_region.begin(), ctx.alignment_region.end()),
        ctx.alignment_region.end());
  } else {
    throw std::invalid_argument(
        fmt::format("CD alignment set '{}': expected \"region:<name>\" or \"now_crop\"", set));
  }

  // Requested regions: GT vertex lists (index into gt_topo) or a null reason.
  const size_t num_regions = input.regions.size();
  std::vector<int> region_index(num_regions, -1);
  CdSequenceResult result;
  result.regions.resize(num_regions);
  for (size_t k = 0; k < num_regions; ++k) {
    CdRegionResult& rr = result.regions[k];
    rr.name = input.regions[k];
    const int r = gt_topo.RegionIndex(rr.name);
    if (r < 0) {
      rr.null_reason = "not defined by the GT topology";
    } else if (!input.pred_topology->HasRegion(rr.name)) {
      rr.null_reason = "not modelled by the prediction";
    } else if (gt_topo.region_vertices[r].empty()) {
      rr.null_reason = "the region has no GT vertices";
    } else {
      region_index[k] = r;
    }
  }

  // Out-of-range ids are marked too: the pooling below names them.
  for (size_t k = 0; k < num_regions; ++k) {
    if (region_index[k] < 0) continue;
    for (uint32_t v : gt_topo.region_vertices[region_index[k]]) {
      if (v >= ctx.reported.size()) ctx.reported.resize(static_cast<size_t>(v) + 1, 0);
      ctx.reported[v] = 1;
    }
  }

  std::vector<std::vector<double>> pooled(num_regions);
  std::vector<double> normal_sum(num_regions, 0), pred_sum(num_regions, 0);
  std::vector<uint64_t> normal_count(num_regions, 0), pred_count(num_regions, 0);
  // One evaluated frame's distances into the pooled statistics, in frame order.
  const auto pool_frame = [&](FrameOutcome f) {
    for (size_t k = 0; k < num_regions; ++k) {
      const int r = region_index[k];
      if (r < 0) continue;
      for (uint32_t v : gt_topo.region_vertices[r]) {
        if (v >= f.distances.size()) {
          throw InputError(fmt::format("GT frame {}: region '{}' has vertex {} but the mesh has {}",
                                       f.result.frame_name, gt_topo.region_names[r], v,
                                       f.distances.size()));
        }
        pooled[k].push_back(f.distances[v]);
        if (options.normal_error && !std::isnan(f.normal_deg[v])) {
          normal_sum[k] += f.normal_deg[v];
          ++normal_count[k];
        }
      }
      for (size_t j = 0; j < f.pred_distances.size(); ++j) {
        if (f.pred_masks[j] >> r & 1u) {
          pred_sum[k] += f.pred_distances[j];
          ++pred_count[k];
        }
      }
    }
    result.frames.push_back(std::move(f.result));
  };
  std::vector<size_t> evaluated;
  for (size_t t = 0; t < input.gt->NumFrames(); t += options.frame_step) {
    if (input.pred->HasFrame(t)) {
      evaluated.push_back(t);
    } else {
      result.skipped_frames.push_back(static_cast<int>(t));
    }
  }
  // The frames are independent (protocol 3.3 aligns each on its own): with several threads and
  // frames, each thread evaluates whole frames, in batches of 4 frames per thread taken
  // dynamically (their ICP iteration counts differ), which scales better than splitting one
  // frame's queries (an ICP iteration is ~0.1 ms of work, too little to share). A frame's
  // numbers do not depend on the thread count and are pooled in frame order, so the results are
  // the same bits; an error is that of the first failing frame in frame order, as in a serial
  // loop. The sources are read concurrently for different frames, as FrameSource allows.
  const int threads = ThreadCount(options);
  const bool by_frame = threads > 1 && evaluated.size() > 1;
  const size_t batch = by_frame ? 4 * static_cast<size_t>(threads) : 1;
  std::vector<std::optional<FrameOutcome>> outcomes(batch);
  std::vector<std::exception_ptr> errors(batch);
  for (size_t first = 0; first < evaluated.size(); first += batch) {
    const int n = static_cast<int>(std::min(batch, evaluated.size() - first));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (by_frame)
    for (int i = 0; i < n; ++i) {
      try {
        outcomes[i] = EvaluateFrame(ctx, evaluated[first + i], by_frame ? 1 : threads);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
    for (int i = 0; i < n; ++i) {
      if (errors[i]) std::rethrow_exception(errors[i]);
      pool_frame(std::move(*outcomes[i]));
      outcomes[i].reset();
    }
  }

  for (size_t k = 0; k < num_regions; ++k) {
    CdRegionResult& rr = result.regions[k];
    if (region_index[k] < 0) continue;
    if (pooled[k].empty()) {
      rr.null_reason = "no evaluated frame (every predicted frame is missing)";
      continue;
    }
    rr.cd = PooledStats(std::move(pooled[k]));
    if (options.symmetric && pred_count[k] > 0) {
      rr.symmetric_cd = 0.5 * (rr.cd->mean + pred_sum[k] / static_cast<double>(pred_count[k]));
    }
    if (options.normal_error && normal_count[k] > 0) {
      rr.normal_error_deg = normal_sum[k] / static_cast<double>(normal_count[k]);
    }
  }
  return result;
}

}  // namespace ssme

// The metrics on arrays: ssme._ssme.compute_ssme_arrays and compute_cd_arrays, called by
// ssme.compute_ssme / ssme.compute_cd (python/ssme/_arrays.py, docs/python.md). Each builds
// ArrayFrameSources over the caller's arrays and runs the library's ComputeSsme (protocol 2) or
// ComputeCdSequence (protocol 3) with the GIL released.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>

#include "metrics/chamfer.h"
#include "metrics/ssme.h"
#include "python/src/bindings.h"

namespace ssme::python {

namespace {

using namespace pybind11::literals;

py::object OptionalFloat(const std::optional<double>& value) {
  return value ? py::object(py::float_(*value)) : py::object(py::none());
}

py::object ReasonOrNone(const std::string& reason) {
  return reason.empty() ? py::object(py::none()) : py::object(py::str(reason));
}

std::vector<bool> PresentFlags(const py::handle& present, size_t frames) {
  if (present.is_none()) return {};
  std::vector<bool> flags;
  for (const py::handle flag : present) flags.push_back(flag.cast<bool>());
  if (flags.size() != frames) {
    throw py::value_error(fmt::format("pred_present: expected {} flags (one per frame), got {}",
                                      frames, flags.size()));
  }
  return flags;
}

// The predicted cameras: one for all frames or one per frame; entries of missing frames may be
// None.
std::vector<FrameCamera> PredictedCameras(const py::list& cameras, const std::vector<bool>& present,
                                          size_t frames, int gt_width, int gt_height) {
  if (cameras.size() != 1 && cameras.size() != frames) {
    throw py::value_error(fmt::format(
        "pred_camera: expected one camera or one per frame ({}), got {}", frames, cameras.size()));
  }
  std::vector<FrameCamera> out;
  for (size_t t = 0; t < cameras.size(); ++t) {
    const std::string name =
        cameras.size() == 1 ? "pred_camera" : fmt::format("pred_camera[{}]", t);
    if (cameras[t].is_none()) {
      if (cameras.size() > 1 && !present.empty() && !present[t]) {
        out.push_back({OrthographicCamera{}, std::nullopt});  // a missing frame's: never read
        continue;
      }
      throw py::type_error(fmt::format("{}: a camera is needed for a present frame", name));
    }
    out.push_back(ToFrameCamera(cameras[t], gt_width, gt_height, name));
  }
  return out;
}

// The views of both vertex arrays, one slot per GT frame in each.
std::pair<StridedVertices, StridedVertices> SequenceViews(const py::array& gt_vertices,
                                                          const py::array& pred_vertices) {
  const StridedVertices gt_view = VerticesView(gt_vertices, "gt_vertices");
  const StridedVertices pred_view = VerticesView(pred_vertices, "pred_vertices");
  if (pred_view.frames != gt_view.frames) {
    throw py::value_error(fmt::format(
        "pred_vertices: {} frames, gt_vertices has {} (one slot per GT frame; mark missing "
        "predicted frames with pred_present)",
        pred_view.frames, gt_view.frames));
  }
  return {gt_view, pred_view};
}

const PinholeCameraObject& GtCamera(const py::handle& camera) {
  if (!py::isinstance<PinholeCameraObject>(camera)) {
    throw py::type_error(
        "gt_camera: expected an ssme.PinholeCamera with image_size=(W, H) (the GT camera is "
        "fixed over the sequence, protocol 1.3)");
  }
  const auto& pinhole = camera.cast<const PinholeCameraObject&>();
  if (pinhole.width == 0) {
    throw py::value_error(
        "gt_camera: image_size=(W, H) is required: it is the GT evaluation image (protocol 1.2)");
  }
  return pinhole;
}

void CheckTopologySize(const Topology& topology, size_t vertices, const std::string& name,
                       const std::string& array) {
  if (topology.num_vertices != vertices) {
    throw py::value_error(fmt::format("{}: the topology '{}' has {} vertices, {} has {}", name,
                                      topology.name, topology.num_vertices, array, vertices));
  }
}

py::dict SsmeResultToPython(const SsmeSequenceResult& result, int num_windows) {
  py::dict regions;
  for (const SsmeRegionResult& region : result.regions) {
    py::array_t<double> ssme_h(num_windows);
    py::array_t<int64_t> frames_per_h(num_windows);
    for (int h = 0; h < num_windows; ++h) {
      const size_t i = static_cast<size_t>(h);
      ssme_h.mutable_at(h) =
          i < region.ssme_h.size() && region.ssme_h[i] ? *region.ssme_h[i] : std::nan("");
      frames_per_h.mutable_at(h) = i < region.frames_per_h.size() ? region.frames_per_h[i] : 0;
    }
    regions[py::str(region.name)] = py::dict(
        "ssme"_a = OptionalFloat(region.ssme), "ssme_h"_a = ssme_h, "frames_per_h"_a = frames_per_h,
        "windows_used"_a = region.windows_used, "coverage"_a = region.coverage,
        "gt_pixels"_a = region.gt_pixels, "both_pixels"_a = region.both_pixels,
        "null_reason"_a = ReasonOrNone(region.null_reason));
  }
  py::dict maps;
  for (const ErrorMap& map : result.error_maps) {
    const std::vector<py::ssize_t> shape = {map.height, map.width};
    py::dict entry("mean_epe"_a = py::array_t<float>(shape, map.mean_epe.data()),
                   "windows"_a = py::array_t<int>(shape, map.windows.data()));
    if (map.flow_h > 0) {
      const std::vector<py::ssize_t> flow_shape = {map.height, map.width, 2};
      entry["flow_h"] = map.flow_h;
      entry["gt_flow"] = py::array_t<float>(flow_shape, map.gt_flow.data());
      entry["pred_flow"] = py::array_t<float>(flow_shape, map.pred_flow.data());
    }
    maps[py::int_(map.frame)] = entry;
  }
  py::list missing;
  for (size_t t : result.missing_frames) missing.append(t);
  return py::dict(
      "regions"_a = regions, "missing_frames"_a = missing, "error_maps"_a = maps,
      "rays_cast"_a = result.rays_cast, "pixel_windows"_a = result.pixel_windows,
      "timing"_a = py::dict("load"_a = result.timing.load, "build"_a = result.timing.build,
                            "cast"_a = result.timing.cast, "evaluate"_a = result.timing.evaluate));
}

py::dict ComputeSsmeArrays(const py::array& gt_vertices, const py::array& gt_triangles,
                           const py::handle& gt_camera, const py::array& pred_vertices,
                           const py::array& pred_triangles, const py::list& pred_cameras,
                           const py::handle& pred_present, const Topology& gt_topology,
                           const py::handle& pred_regions, int windows, int stride,
                           double min_coverage, const std::vector<int>& error_map_frames,
                           int flow_h, int threads) {
  const auto [gt_view, pred_view] = SequenceViews(gt_vertices, pred_vertices);
  CheckTopologySize(gt_topology, gt_view.vertices, "gt_regions", "gt_vertices");
  const PinholeCameraObject& gt_pinhole = GtCamera(gt_camera);
  const std::vector<bool> present = PresentFlags(pred_present, gt_view.frames);

  const ArrayFrameSource gt(gt_view, TrianglesFrom(gt_triangles, "gt_triangles", gt_view.vertices),
                            {FrameCamera{gt_pinhole.camera, std::nullopt}}, {});
  const ArrayFrameSource pred(
      pred_view, TrianglesFrom(pred_triangles, "pred_triangles", pred_view.vertices),
      PredictedCameras(pred_cameras, present, gt_view.frames, gt_pinhole.width, gt_pinhole.height),
      present);

  SsmeInput input;
  input.gt = &gt;
  input.pred = &pred;
  input.width = gt_pinhole.width;
  input.height = gt_pinhole.height;
  input.gt_vertex_regions = gt_topology.VertexRegionMasks();
  std::vector<std::string> declared;
  if (!pred_regions.is_none()) declared = pred_regions.cast<std::vector<std::string>>();
  for (const std::string& name : gt_topology.region_names) {
    const bool modelled = pred_regions.is_none() ||
                          std::find(declared.begin(), declared.end(), name) != declared.end();
    input.regions.push_back({name, modelled});
  }
  SsmeOptions options;
  options.num_windows = windows;
  options.stride = stride;
  options.min_coverage = min_coverage;
  options.num_threads = threads;
  options.error_map_frames = error_map_frames;
  options.flow_h = flow_h;
  SsmeSequenceResult result;
  {
    py::gil_scoped_release release;
    result = ComputeSsme(input, options);
  }
  return SsmeResultToPython(result, windows);
}

CdAlignment AlignmentFrom(const std::string& name) {
  if (name == "similarity") return CdAlignment::kSimilarity;
  if (name == "rigid") return CdAlignment::kRigid;
  if (name == "none") return CdAlignment::kNone;
  throw py::value_error(
      fmt::format("alignment: expected \"similarity\", \"rigid\" or \"none\", got \"{}\"", name));
}

py::dict CdResultToPython(const CdSequenceResult& result) {
  py::dict regions;
  for (const CdRegionResult& region : result.regions) {
    py::object cd = py::none();
    if (region.cd) {
      cd = py::dict("mean"_a = region.cd->mean, "median"_a = region.cd->median,
                    "std"_a = region.cd->std, "count"_a = region.cd->count);
    }
    regions[py::str(region.name)] =
        py::dict("cd"_a = cd, "null_reason"_a = ReasonOrNone(region.null_reason),
                 "symmetric_cd"_a = OptionalFloat(region.symmetric_cd),
                 "normal_error_deg"_a = OptionalFloat(region.normal_error_deg));
  }
  py::list frames;
  for (const CdFrameResult& frame : result.frames) {
    py::object distances = py::none();
    if (!frame.distances.empty()) {
      distances = py::array_t<float>(static_cast<py::ssize_t>(frame.distances.size()),
                                     frame.distances.data());
    }
    frames.append(py::dict("frame"_a = frame.frame, "scale"_a = frame.gt_from_pred.scale,
                           "rotation"_a = MatrixToNumpy(frame.gt_from_pred.rotation),
                           "translation"_a = VectorToNumpy(frame.gt_from_pred.translation),
                           "iterations"_a = frame.iterations, "converged"_a = frame.converged,
                           "final_msd"_a = frame.final_msd,
                           "alignment_size"_a = frame.alignment_size, "distances"_a = distances));
  }
  return py::dict("regions"_a = regions, "frames"_a = frames,
                  "skipped_frames"_a = result.skipped_frames);
}

py::dict ComputeCdArrays(const py::array& gt_vertices, const py::array& gt_triangles,
                         const py::array& pred_vertices, const py::array& pred_triangles,
                         const py::handle& pred_present, const Topology& gt_topology,
                         const Topology& pred_topology, const py::handle& regions,
                         const std::string& alignment, int frame_step, int max_iterations,
                         double tolerance, const std::string& alignment_set, bool symmetric,
                         bool normal_error, int export_frame, int threads) {
  const auto [gt_view, pred_view] = SequenceViews(gt_vertices, pred_vertices);
  CheckTopologySize(gt_topology, gt_view.vertices, "gt_regions", "gt_vertices");
  CheckTopologySize(pred_topology, pred_view.vertices, "pred_regions", "pred_vertices");
  const std::vector<bool> present = PresentFlags(pred_present, gt_view.frames);
  // CD reads the 3D vertex sets only; the frames' cameras are not used (protocol 3).
  const FrameCamera no_camera{OrthographicCamera{}, std::nullopt};
  const ArrayFrameSource gt(gt_view, TrianglesFrom(gt_triangles, "gt_triangles", gt_view.vertices),
                            {no_camera}, {});
  const ArrayFrameSource pred(pred_view,
                              TrianglesFrom(pred_triangles, "pred_triangles", pred_view.vertices),
                              {no_camera}, present);
  CdInput input;
  input.gt = &gt;
  input.pred = &pred;
  input.gt_topology = &gt_topology;
  input.pred_topology = &pred_topology;
  input.regions =
      regions.is_none() ? gt_topology.region_names : regions.cast<std::vector<std::string>>();
  input.export_frame = export_frame;
  CdOptions options;
  options.alignment = AlignmentFrom(alignment);
  options.frame_step = frame_step;
  options.max_iterations = max_iterations;
  options.tolerance = tolerance;
  options.alignment_set = alignment_set;
  options.symmetric = symmetric;
  options.normal_error = normal_error;
  options.num_threads = threads;
  CdSequenceResult result;
  {
    py::gil_scoped_release release;
    result = ComputeCdSequence(input, options);
  }
  return CdResultToPython(result);
}

}  // namespace

void BindMetrics(py::module_& m) {
  m.def("compute_ssme_arrays", &ComputeSsmeArrays, "gt_vertices"_a, "gt_triangles"_a, "gt_camera"_a,
        "pred_vertices"_a, "pred_triangles"_a, "pred_cameras"_a, "pred_present"_a, "gt_topology"_a,
        "pred_regions"_a, "windows"_a, "stride"_a, "min_coverage"_a, "error_map_frames"_a,
        "flow_h"_a, "threads"_a,
        "ComputeSsme on arrays (protocol 2); called by ssme.compute_ssme.");
  m.def("compute_cd_arrays", &ComputeCdArrays, "gt_vertices"_a, "gt_triangles"_a, "pred_vertices"_a,
        "pred_triangles"_a, "pred_present"_a, "gt_topology"_a, "pred_topology"_a, "regions"_a,
        "alignment"_a, "frame_step"_a, "max_iterations"_a, "tolerance"_a, "alignment_set"_a,
        "symmetric"_a, "normal_error"_a, "export_frame"_a, "threads"_a,
        "ComputeCdSequence on arrays (protocol 3); called by ssme.compute_cd.");
}

}  // namespace ssme::python

"""The metrics on arrays: compute_ssme (protocol 2) and compute_cd (protocol 3).

Both hand the arrays to the C++ engine as they are: float32 and float64 vertex arrays with any
strides are read in place, frame by frame, while the engine runs with the GIL released (the
arrays must not be modified by another thread meanwhile). Only a Python list (or another
array-like that is not an ndarray) is converted, once, by numpy.asarray.
"""

from collections.abc import Mapping

import numpy as np

from . import _ssme


def _as_array(value, name):
    try:
        return np.asarray(value)
    except Exception as error:  # numpy raises several types for ragged input
        raise TypeError(f"{name}: expected an array ({error})") from None


def _option(value, name, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name}: must be >= {minimum}, got {value}")
    return int(value)


def _gt_topology(gt_regions, num_vertices, keypoints=None):
    """The GT topology: a Topology, {name: vertex ids} or None (one region "face", all vertices)."""
    if isinstance(gt_regions, _ssme.Topology):
        if keypoints is None:
            return gt_regions
        return _ssme.Topology(gt_regions.num_vertices, gt_regions.regions, keypoints,
                              gt_regions.triangles, gt_regions.name)
    if gt_regions is None:
        gt_regions = {"face": np.arange(num_vertices)}
    if not isinstance(gt_regions, Mapping):
        raise TypeError("gt_regions: expected an ssme.Topology, a dict {name: vertex ids} or None")
    return _ssme.Topology(num_vertices, dict(gt_regions), keypoints, None, "gt_regions")


def _region_names(pred_regions):
    """The regions a prediction declares: None (every GT region), a Topology or names."""
    if pred_regions is None:
        return None
    if isinstance(pred_regions, _ssme.Topology):
        return list(pred_regions.region_names)
    if isinstance(pred_regions, str):
        raise TypeError("pred_regions: expected region names (a list), an ssme.Topology or None")
    return [str(name) for name in pred_regions]


def _present(pred_present, frames):
    if pred_present is None:
        return None
    present = np.asarray(pred_present)
    if present.shape != (frames,):
        raise ValueError(f"pred_present: expected shape ({frames},) (one flag per frame), got "
                         f"{present.shape}")
    return [bool(flag) for flag in present]


def _cameras(pred_camera):
    if isinstance(pred_camera, (list, tuple)):
        return list(pred_camera)
    return [pred_camera]


def compute_ssme(gt_vertices, gt_triangles, gt_camera, pred_vertices, pred_triangles,
                 pred_camera, gt_regions=None, pred_regions=None, windows=30, stride=1,
                 min_coverage=0.5, error_map_frames=(), threads=0, pred_present=None,
                 flow_h=0):
    """The screen space motion error of one sequence (protocol 2), per GT region.

    gt_vertices (F, V, 3) and pred_vertices (F, V', 3): float32 or float64; gt_triangles (T, 3)
    and pred_triangles (T', 3): integer vertex indices. gt_camera: an ssme.PinholeCamera with
    image_size=(W, H), the GT evaluation image. pred_camera: one camera for every frame or a list
    of F (ssme.PinholeCamera, ssme.OrthographicCamera, ssme.ortho_crop_camera(...) or
    ssme.ScreenCamera; None for a missing frame). gt_regions: an ssme.Topology of the GT mesh, a
    dict {name: vertex ids}, or None (one region "face" of every vertex). pred_regions: the
    regions the prediction models (an ssme.Topology or names; None: all). pred_present: (F,)
    bools, False for a missing predicted frame (protocol 2.9). error_map_frames: frames t whose
    error map (protocol 2.11) is returned; flow_h in 1..windows adds the GT and predicted flows
    of window (t, t + flow_h).

    Returns {"regions": {name: {"ssme", "ssme_h" (windows,) NaN where undefined, "frames_per_h",
    "windows_used", "coverage", "gt_pixels", "both_pixels", "null_reason"}}, "missing_frames",
    "error_maps": {t: {"mean_epe", "windows"[, "flow_h", "gt_flow", "pred_flow"]}},
    "rays_cast", "pixel_windows", "timing"}. Raises ssme.InputError (a ValueError) with the
    library's message for inconsistent data, ValueError / TypeError naming the argument for an
    array of the wrong shape or type.
    """
    gt_vertices = _as_array(gt_vertices, "gt_vertices")
    pred_vertices = _as_array(pred_vertices, "pred_vertices")
    windows = _option(windows, "windows", 1)
    stride = _option(stride, "stride", 1)
    threads = _option(threads, "threads", 0)
    flow_h = _option(flow_h, "flow_h", 0)
    if flow_h > windows:
        raise ValueError(f"flow_h: must be in 0..windows ({windows}), got {flow_h}")
    if not 0 <= float(min_coverage) <= 1:
        raise ValueError(f"min_coverage: must be in [0, 1], got {min_coverage}")
    frames = gt_vertices.shape[0] if gt_vertices.ndim == 3 else 0
    maps = [_option(t, "error_map_frames[]", 0) for t in error_map_frames]
    for t in maps:
        if t >= frames:
            raise ValueError(f"error_map_frames: frame {t} is beyond the last frame "
                             f"({frames - 1})")
    num_vertices = gt_vertices.shape[1] if gt_vertices.ndim == 3 else 0
    return _ssme.compute_ssme_arrays(
        gt_vertices, _as_array(gt_triangles, "gt_triangles"), gt_camera, pred_vertices,
        _as_array(pred_triangles, "pred_triangles"), _cameras(pred_camera),
        _present(pred_present, frames), _gt_topology(gt_regions, max(num_vertices, 1)),
        _region_names(pred_regions), windows, stride, float(min_coverage), maps, flow_h, threads)


def _pred_topology(pred_regions, num_vertices, keypoints, gt_topology):
    if isinstance(pred_regions, _ssme.Topology):
        if keypoints is None:
            return pred_regions
        return _ssme.Topology(pred_regions.num_vertices, pred_regions.regions, keypoints,
                              pred_regions.triangles, pred_regions.name)
    names = _region_names(pred_regions)
    if names is None:
        names = gt_topology.region_names
    return _ssme.Topology(num_vertices, {name: [] for name in names}, keypoints, None,
                          "pred_regions")


def compute_cd(gt_vertices, gt_triangles, pred_vertices, pred_triangles, gt_regions=None,
               pred_regions=None, gt_keypoints=None, pred_keypoints=None, alignment="similarity",
               frame_step=1, max_iterations=200, tolerance=1e-4, alignment_set="region:face",
               symmetric=False, normal_error=False, export_frame=None, regions=None,
               pred_present=None, threads=0):
    """The scan-to-mesh distance after NoW-style alignment (protocol 3), per GT region.

    gt_vertices (F, V, 3), pred_vertices (F, V', 3): the 3D vertex sets; triangles as in
    compute_ssme (gt_triangles is used by symmetric and normal_error). gt_regions / pred_regions:
    ssme.Topology objects (their keypoints7 are used), or as in compute_ssme; gt_keypoints /
    pred_keypoints: 7 keypoints in NoW order (each a vertex id or a (triangle, bary) pair),
    replacing the topologies' (required unless alignment is "none"). alignment: "similarity",
    "rigid" or "none" (ssme_eval --cd-alignment); frame_step: every k-th frame (--cd-every);
    max_iterations, tolerance: the ICP stop rule; alignment_set: "region:<name>" or "now_crop";
    symmetric, normal_error: the extra statistics of protocol 3.7; export_frame: keep that
    frame's per-vertex distances; regions: GT regions to report (default all).

    Returns {"regions": {name: {"cd": {"mean", "median", "std", "count"} | None, "null_reason",
    "symmetric_cd", "normal_error_deg"}}, "frames": [{"frame", "scale", "rotation",
    "translation", "iterations", "converged", "final_msd", "alignment_size", "distances"}],
    "skipped_frames"}. Raises as compute_ssme.
    """
    gt_vertices = _as_array(gt_vertices, "gt_vertices")
    pred_vertices = _as_array(pred_vertices, "pred_vertices")
    frame_step = _option(frame_step, "frame_step", 1)
    max_iterations = _option(max_iterations, "max_iterations", 0)
    threads = _option(threads, "threads", 0)
    if not float(tolerance) >= 0:
        raise ValueError(f"tolerance: must be >= 0, got {tolerance}")
    frames = gt_vertices.shape[0] if gt_vertices.ndim == 3 else 0
    num_gt = gt_vertices.shape[1] if gt_vertices.ndim == 3 else 1
    num_pred = pred_vertices.shape[1] if pred_vertices.ndim == 3 else 1
    gt_topology = _gt_topology(gt_regions, num_gt, gt_keypoints)
    pred_topology = _pred_topology(pred_regions, num_pred, pred_keypoints, gt_topology)
    if export_frame is None:
        export_frame = -1
    else:
        export_frame = _option(export_frame, "export_frame", 0)
    return _ssme.compute_cd_arrays(
        gt_vertices, _as_array(gt_triangles, "gt_triangles"), pred_vertices,
        _as_array(pred_triangles, "pred_triangles"), _present(pred_present, frames), gt_topology,
        pred_topology, None if regions is None else [str(r) for r in regions], str(alignment),
        frame_step, max_iterations, float(tolerance), str(alignment_set), bool(symmetric),
        bool(normal_error), export_frame, threads)

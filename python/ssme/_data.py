"""Files through the library: the adapters' ground truth and predictions as arrays, the whole
ssme_eval run, and the reports' leaderboard and Table 2 of results (docs/python.md)."""

import json
import os
import pathlib
from dataclasses import dataclass, field

import numpy as np

from . import _ssme


@dataclass
class GtSequence:
    """One GT sequence (protocol 5.3) as the metrics see it."""

    index: int  # position in benchmark.json
    id: str
    subject: str
    segment: str
    camera_name: str  # the KRT camera
    frames: list  # frame names, t = 0..F-1 (protocol 5.4)
    camera: _ssme.PinholeCamera  # with image_size = the evaluation image
    vertices: np.ndarray  # (F, V, 3) float32, head pose applied (protocol 5.5)
    triangles: np.ndarray  # (T, 3) uint32
    head_pose_applied: bool
    frame_step: object  # int or None (protocol 5.6)
    frame_gaps: list


@dataclass
class GroundTruth:
    """A GT tree (protocol 5.1) loaded by the library's ground-truth adapter."""

    dir: str
    name: str
    image_size: tuple  # (W, H)
    topology: _ssme.Topology
    sequences: list
    _handle: object = field(repr=False, default=None)

    def sequence(self, sequence_id):
        """The sequence with this id (KeyError if there is none)."""
        for sequence in self.sequences:
            if sequence.id == sequence_id:
                return sequence
        raise KeyError(sequence_id)


@dataclass
class PredictionSequence:
    """One predicted sequence, matched frame by frame to its GT sequence (protocol 5.7)."""

    index: int
    id: str
    vertices: np.ndarray  # (F, V', 3) float32 as the adapter hands them on; 0 at missing frames
    triangles: np.ndarray  # (T', 3) uint32
    cameras: list  # F cameras in GT pixels, None at missing frames
    present: np.ndarray  # (F,) bool
    missing_frames: list  # names
    unmatched_files: list
    warnings: list  # sanity checks in "warn" mode


@dataclass
class Prediction:
    """One entry of a method folder (protocol 5.7) loaded by its adapter."""

    dir: str
    name: str
    category: str
    adapter: str
    folder: str
    id: str
    temporal_sigma: float
    topology: _ssme.Topology
    sequences: list

    def sequence(self, sequence_id):
        """The sequence with this id (KeyError if there is none)."""
        for sequence in self.sequences:
            if sequence.id == sequence_id:
                return sequence
        raise KeyError(sequence_id)


def load_gt(gt_dir, apply_head_pose=None, sequences=None):
    """The GT tree gt_dir (benchmark.json, KRT, meshes) as arrays and cameras.

    apply_head_pose: None (benchmark.json / the files decide, protocol 5.5), True or False.
    sequences: ids to load (default all; the others are not read). Raises ssme.InputError with
    the message ssme_eval prints.
    """
    data = _ssme.load_gt_arrays(os.fspath(gt_dir), apply_head_pose,
                                None if sequences is None else list(sequences))
    return GroundTruth(
        dir=data["dir"], name=data["name"], image_size=tuple(data["image_size"]),
        topology=data["topology"],
        sequences=[GtSequence(**sequence) for sequence in data["sequences"]],
        _handle=data["handle"])


def load_prediction(method_dir, gt, smoothed=False, strict=False):
    """A method folder (method.json and its sequences) matched to the loaded GT, as arrays.

    smoothed: the entry filtered by options.temporal_sigma (protocol 5.13) instead of the raw
    one. strict: sanity-check warnings are errors (ssme_eval --strict). Vertices and cameras
    are those the adapter hands to the metrics (screen: (x, y_img, d) with an identity
    orthographic camera; every camera in GT pixels). Raises ssme.InputError.
    """
    if not isinstance(gt, GroundTruth):
        raise TypeError("gt: expected the GroundTruth of ssme.load_gt")
    data = _ssme.load_prediction_arrays(os.fspath(method_dir), gt._handle, bool(smoothed),
                                        bool(strict), [s.index for s in gt.sequences])
    sequences = []
    for sequence in data.pop("sequences"):
        sequence["present"] = np.asarray(sequence["present"], dtype=bool)
        sequences.append(PredictionSequence(**sequence))
    return Prediction(sequences=sequences, **data)


def evaluate(gt_dir, pred_dir, out_dir="ssme_out", windows=30, stride=1, min_coverage=0.5,
             cd_alignment="similarity", cd_every=1, threads=0, shard="0/1", strict=False,
             heatmaps=(), heatmap_max=None, quiet=False, ci=False):
    """Runs ssme_eval --gt gt_dir --pred pred_dir --out out_dir with these options (docs/cli.md).

    The same code as the program: the same cache, files and bytes in out_dir. Returns
    {"results": {entry id: the results/<id>.json dict}, "leaderboard": leaderboard.json as a
    dict, "files": {"results": [...], "leaderboard", "markdown", "latex", "html"},
    "computed", "cached"}; a shard run (shard "i/N", N > 1) returns its counts and no results.
    Raises ssme.InputError (bad data) or ssme.UsageError (a bad option), both ValueErrors, with
    the message ssme_eval prints.
    """
    config = _ssme._EvalConfig()
    config.windows = int(windows)
    config.stride = int(stride)
    config.min_coverage = float(min_coverage)
    config.cd_alignment = str(cd_alignment)
    config.cd_every = int(cd_every)
    config.strict = bool(strict)
    config.heatmap_frames = [int(t) for t in heatmaps]
    if heatmap_max is not None:
        if not float(heatmap_max) > 0 or not np.isfinite(float(heatmap_max)):
            raise _ssme.UsageError(
                f"--heatmap-max must be a finite number of pixels > 0, not {heatmap_max}")
        config.heatmap_max = float(heatmap_max)
    if int(threads) < 0:
        raise _ssme.UsageError("--threads must be 0 (all cores) or more")
    run = _ssme.evaluate_run(os.fspath(gt_dir), os.fspath(pred_dir), os.fspath(out_dir), config,
                             int(threads), str(shard), bool(quiet), bool(ci))
    results = {}
    for text in run["results"]:
        entry = json.loads(text)
        results[entry["method"]["id"]] = entry
    out = {"results": results, "computed": run["computed"], "cached": run["cached"],
           "leaderboard": None,
           "files": {"results": run["result_files"], "leaderboard": run["leaderboard"],
                     "markdown": run["markdown"], "latex": run["latex"], "html": run["html"]}}
    if run["leaderboard"]:
        out["leaderboard"] = json.loads(pathlib.Path(run["leaderboard"]).read_text())
    return out


def read_results(source):
    """Results dicts (protocol 5.15) from an output folder (the results/*.json of its current
    output set, protocol 6.6), a results file, a list of files or dicts, or the dict
    ssme.evaluate returns. A results file inside an output folder must be a member of its
    current set (ssme.InputError otherwise)."""
    if isinstance(source, dict):
        if "results" in source and isinstance(source["results"], dict):
            return list(source["results"].values())
        return [source]
    if isinstance(source, (str, os.PathLike)):
        path = pathlib.Path(source)
        if path.is_dir():
            # The members of the folder's current output set only (protocol 6.6).
            files = [pathlib.Path(f) for f in _ssme.output_set_results(os.fspath(path))]
            if not files:
                raise _ssme.InputError(f"{path}: its output set has no results/*.json")
            return [json.loads(f.read_text()) for f in files]
        return [_read_results_file(path)]
    return [item if isinstance(item, dict) else _read_results_file(pathlib.Path(item))
            for item in source]


def _read_results_file(path):
    _ssme.check_current_output(os.fspath(path))
    return json.loads(pathlib.Path(path).read_text())


def _texts(results):
    return [json.dumps(entry) for entry in read_results(results)]


def leaderboard(results):
    """leaderboard.json (protocol 5.16) of results, as the reports build it."""
    return json.loads(_ssme.leaderboard_json(_texts(results)))


def table2(results, format="markdown", intervals=False):
    """The paper's Table 2 of results: "markdown" (leaderboard.md, a plain-text table) or
    "latex" (leaderboard.tex), as ssme_eval writes them; intervals: --ci."""
    if format not in ("markdown", "latex"):
        raise ValueError(f'format: expected "markdown" or "latex", got {format!r}')
    return _ssme.results_table(_texts(results), format == "latex", bool(intervals))

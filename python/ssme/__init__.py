"""The FlowFace SSME benchmark from Python: the C++ library's metrics, adapters and evaluation run.

    import ssme
    gt = ssme.load_gt("demo_data/gt")
    pred = ssme.load_prediction("demo_data/pred/flowface", gt)
    seq, p = gt.sequences[0], pred.sequences[0]
    r = ssme.compute_ssme(seq.vertices, seq.triangles, seq.camera, p.vertices, p.triangles,
                          p.cameras, gt_regions=gt.topology, pred_regions=pred.topology,
                          pred_present=p.present)

Every number comes from the same C++ code as the command-line program ssme_eval; docs/python.md
lists every function, argument, return key and exception.
"""

import os as _os
import pathlib as _pathlib

# The library's OpenMP regions run beside Embree's TBB pool; with libgomp's default (spinning)
# wait policy the two fight for the cores (core/thread_policy.h). libgomp reads the policy once,
# when it is loaded with the extension module below, so it is set here unless the user chose one.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# The shipped topology descriptors (protocol 5.14) travel with the package.
_REGIONS = _pathlib.Path(__file__).resolve().with_name("regions")
if _REGIONS.is_dir():
    _os.environ.setdefault("SSME_REGIONS_DIR", str(_REGIONS))

from ._ssme import (  # noqa: E402
    InputError,
    OrthographicCamera,
    PinholeCamera,
    ScreenCamera,
    Topology,
    UsageError,
    load_topology,
    ortho_crop_camera,
    shipped_regions_dir,
    tool_version,
)
from ._arrays import compute_cd, compute_ssme  # noqa: E402
from ._data import (  # noqa: E402
    GroundTruth,
    GtSequence,
    Prediction,
    PredictionSequence,
    evaluate,
    leaderboard,
    load_gt,
    load_prediction,
    read_results,
    table2,
)

__version__ = tool_version

__all__ = [
    "GroundTruth",
    "GtSequence",
    "InputError",
    "OrthographicCamera",
    "PinholeCamera",
    "Prediction",
    "PredictionSequence",
    "ScreenCamera",
    "Topology",
    "UsageError",
    "compute_cd",
    "compute_ssme",
    "evaluate",
    "leaderboard",
    "load_gt",
    "load_prediction",
    "load_topology",
    "ortho_crop_camera",
    "read_results",
    "shipped_regions_dir",
    "table2",
]

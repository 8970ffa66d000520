"""The Python routes give the CLI's numbers bit for bit on the demo subset (conftest.py).

1. ssme.evaluate runs what ssme_eval runs: the same files, byte for byte, and results dicts
   equal to the results files.
2. The arrays of ssme.load_gt / ssme.load_prediction through ssme.compute_ssme and
   ssme.compute_cd give, for every entry and sequence, exactly the per-sequence SSME-bar,
   SSME_h, frames per h, coverage, null reasons, CD statistics and ICP transforms of the CLI's
   results files (== on doubles, no tolerance).
"""

import json
import math

import numpy as np
import pytest

import ssme
from conftest import DEMO_EVAL_OPTIONS


@pytest.fixture(scope="module")
def python_run(tmp_path_factory, demo_data):
    out = tmp_path_factory.mktemp("python_out")
    return out, ssme.evaluate(demo_data / "gt", demo_data / "pred", out, quiet=True,
                              **DEMO_EVAL_OPTIONS)


def test_evaluate_writes_the_cli_files(cli_run, python_run):
    out, run = python_run
    cli_out = cli_run["out"]
    written = sorted(p.relative_to(cli_out) for p in cli_out.rglob("*") if p.is_file())
    assert written == sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
    assert len(written) > 10
    for relative in written:
        assert (out / relative).read_bytes() == (cli_out / relative).read_bytes(), relative
    assert run["computed"] == len(cli_run["results"]) and run["cached"] == 0


def test_evaluate_returns_the_results_files(cli_run, python_run):
    out, run = python_run
    assert run["results"] == cli_run["results"]
    assert run["leaderboard"] == json.loads((cli_run["out"] / "leaderboard.json").read_text())
    assert [e["id"] for e in run["leaderboard"]["entries"]]
    assert run["files"]["html"].endswith("report.html")


def test_evaluate_again_takes_the_cache(python_run, demo_data):
    out, first = python_run
    again = ssme.evaluate(demo_data / "gt", demo_data / "pred", out, quiet=True,
                          **DEMO_EVAL_OPTIONS)
    assert again["computed"] == 0 and again["cached"] == first["computed"]
    assert again["results"] == first["results"]


def _same_optional(python_value, json_value):
    """A Python float (None or NaN: undefined) equals a results-file value (null: undefined)."""
    if json_value is None:
        return python_value is None or (isinstance(python_value, float)
                                        and math.isnan(python_value))
    return python_value == json_value


@pytest.fixture(scope="module")
def gt(demo_data):
    return ssme.load_gt(demo_data / "gt")


def test_arrays_give_the_cli_numbers(cli_run, gt, demo_data):
    config = next(iter(cli_run["results"].values()))["config"]
    compared = missing = 0
    for entry_id, results in cli_run["results"].items():
        method = results["method"]
        pred = ssme.load_prediction(demo_data / "pred" / method["folder"], gt,
                                    smoothed=method["temporal_sigma"] > 0)
        assert pred.id == entry_id
        for gt_seq, pred_seq, expected in zip(gt.sequences, pred.sequences,
                                              results["sequences"]):
            assert expected["id"] == gt_seq.id == pred_seq.id
            assert pred_seq.missing_frames == expected["missing_frames"]
            missing += len(expected["missing_frames"])
            ssme_result = ssme.compute_ssme(
                gt_seq.vertices, gt_seq.triangles, gt_seq.camera, pred_seq.vertices,
                pred_seq.triangles, pred_seq.cameras, gt_regions=gt.topology,
                pred_regions=pred.topology, windows=config["windows"], stride=config["stride"],
                min_coverage=config["min_coverage"], pred_present=pred_seq.present)
            cd_result = ssme.compute_cd(
                gt_seq.vertices, gt_seq.triangles, pred_seq.vertices, pred_seq.triangles,
                gt_regions=gt.topology, pred_regions=pred.topology,
                alignment=config["cd_alignment"], frame_step=config["cd_every"],
                pred_present=pred_seq.present)
            for name, region in expected["regions"].items():
                got = ssme_result["regions"][name]
                assert got["ssme"] == region["ssme"], (entry_id, name)
                assert got["coverage"] == region["coverage"], (entry_id, name)
                assert got["windows_used"] == region["windows_used"]
                assert list(got["frames_per_h"]) == region["frames_per_h"]
                assert all(_same_optional(float(a), b)
                           for a, b in zip(got["ssme_h"], region["ssme_h"])), (entry_id, name)
                assert got["null_reason"] == region.get("ssme_reason")
                cd = cd_result["regions"][name]
                if region["cd"] is None:
                    assert cd["cd"] is None and cd["null_reason"] == region["cd_reason"]
                else:
                    assert cd["cd"] == region["cd"], (entry_id, name)
            frames = [f for f in cd_result["frames"]]
            assert len(frames) == len(expected["cd_frames"])
            for got, want in zip(frames, expected["cd_frames"]):
                assert gt_seq.frames[got["frame"]] == want["frame"]
                assert got["scale"] == want["scale"]
                assert got["rotation"].tolist() == want["rotation"]
                assert got["translation"].tolist() == want["translation"]
                assert got["iterations"] == want["iterations"]
                assert got["converged"] == want["converged"]
                assert got["final_msd"] == want["final_msd"]
            compared += 1
    assert compared == len(cli_run["results"]) * len(gt.sequences) >= 6
    assert missing == 2  # deca_like and deca_like_smoothed (conftest.py)


def test_error_maps_match_the_cli_pngs(cli_run, gt, demo_data):
    """The map of frame 0 from arrays is the one the CLI rendered: same defined pixels."""
    results = cli_run["results"]["flowface_like"]
    pred = ssme.load_prediction(demo_data / "pred" / "flowface_like", gt)
    seq, pred_seq = gt.sequences[0], pred.sequences[0]
    result = ssme.compute_ssme(seq.vertices, seq.triangles, seq.camera, pred_seq.vertices,
                               pred_seq.triangles, pred_seq.cameras, gt_regions=gt.topology,
                               pred_regions=pred.topology, error_map_frames=[0, 30],
                               pred_present=pred_seq.present)
    recorded = {m["frame_index"]: m for m in results["sequences"][0]["error_maps"]}
    for t, error_map in result["error_maps"].items():
        mean_epe = error_map["mean_epe"]
        assert mean_epe.shape == (gt.image_size[1], gt.image_size[0])
        assert int(np.isfinite(mean_epe).sum()) == recorded[t]["valid_pixels"] > 0
        assert int((error_map["windows"] > 0).sum()) == recorded[t]["valid_pixels"]

"""The paper's figures (ssme.plot): written as PNG, PDF and SVG, non-empty, from the results of
the demo subset; Table 2 is the CLI's leaderboard.md / leaderboard.tex."""

import numpy as np
import pytest

import ssme
import ssme.plot


def check_written(paths, stem):
    assert [p.suffix for p in paths] == [".png", ".pdf", ".svg"]
    for path in paths:
        assert path.name == stem + path.suffix and path.stat().st_size > 1000, path
    assert paths[0].read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert paths[1].read_bytes().startswith(b"%PDF")
    assert b"<svg" in paths[2].read_bytes()[:2000]


def test_ssme_curves(cli_run, tmp_path):
    paths = ssme.plot.ssme_curves(cli_run["out"], tmp_path / "fig4")
    check_written(paths, "fig4")
    svg = paths[2].read_text()
    board = ssme.leaderboard(cli_run["out"])
    for entry in board["entries"]:
        assert entry["method"] in svg  # one legend label per entry
    only = ssme.plot.ssme_curves(list(cli_run["results"].values()), tmp_path / "face.png",
                                 regions=["face"], categories=["sequence"])
    check_written(only, "face")
    with pytest.raises(ValueError, match="no region 'chin'"):
        ssme.plot.ssme_curves(cli_run["out"], tmp_path / "x", regions=["chin"])


def test_error_map_grid(demo_data, tmp_path):
    """Fig. 5 from the error maps of compute_ssme: rows (sequence, frame), columns trackers."""
    gt = ssme.load_gt(demo_data / "gt")
    sequence = gt.sequences[0]
    rows = {}
    for folder in ("flowface_like", "hrn_like"):
        pred = ssme.load_prediction(demo_data / "pred" / folder, gt)
        p = pred.sequences[0]
        result = ssme.compute_ssme(sequence.vertices, sequence.triangles, sequence.camera,
                                   p.vertices, p.triangles, p.cameras, gt_regions=gt.topology,
                                   pred_regions=pred.topology, pred_present=p.present,
                                   error_map_frames=[0, 30])
        for t, error_map in result["error_maps"].items():
            rows.setdefault(f"{sequence.id} t={t}", {})[pred.name] = error_map["mean_epe"]
    assert len(rows) == 2 and all(len(row) == 2 for row in rows.values())
    paths = ssme.plot.error_map_grid(rows, tmp_path / "fig5", vmax=8)
    check_written(paths, "fig5")
    svg = paths[2].read_text()
    assert "FlowFace-like" in svg and "t=30" in svg
    with pytest.raises(ValueError, match="no error map given"):
        ssme.plot.error_map_grid({}, tmp_path / "empty")
    with pytest.raises(ValueError, match="expected 2D error maps"):
        ssme.plot.error_map_grid([[np.zeros(3)]], tmp_path / "bad")


def test_table2(cli_run, tmp_path):
    out = cli_run["out"]
    assert ssme.table2(out) == (out / "leaderboard.md").read_text()
    assert ssme.table2(out, format="latex") == (out / "leaderboard.tex").read_text()
    assert ssme.plot.table2 is ssme.table2
    paths = ssme.plot.table2_figure(out, tmp_path / "table2")
    check_written(paths, "table2")
    with pytest.raises(ValueError, match="format"):
        ssme.table2(out, format="html")

"""Bad arrays and bad files raise with a message naming the argument or the file: the library's
InputError is ssme.InputError, a ValueError with the message ssme_eval prints."""

import re
import shutil
import subprocess

import numpy as np
import pytest

import ssme
from conftest import run_cli
from test_arrays import F, H, W, camera, grid_plane, translating


@pytest.fixture(scope="module")
def plane():
    vertices, triangles = grid_plane(5, 1000.0, 1000.0)
    return translating(vertices, (1, 0, 0)).astype(np.float32), triangles


def ssme_of(gt, triangles, pred=None, pred_triangles=None, **options):
    return ssme.compute_ssme(gt, triangles, camera(), gt if pred is None else pred,
                             triangles if pred_triangles is None else pred_triangles, camera(),
                             windows=3, **options)


def test_shapes_and_dtypes_name_the_argument(plane):
    gt, triangles = plane
    with pytest.raises(ValueError, match=re.escape(
            "gt_vertices: expected an array of shape (F, V, 3) (frames, vertices, xyz), got "
            f"shape ({F}, {gt.shape[1]}, 2)")):
        ssme_of(gt[:, :, :2], triangles, pred=gt)
    with pytest.raises(ValueError, match=re.escape("pred_vertices: expected an array of shape")):
        ssme_of(gt, triangles, pred=gt[0])
    with pytest.raises(TypeError, match="gt_vertices: expected float32 or float64 values in "
                                        "native byte order, got int32"):
        ssme_of(gt.astype(np.int32), triangles, pred=gt)
    with pytest.raises(TypeError, match="native byte order, got >f8"):
        ssme_of(gt.astype(">f8"), triangles, pred=gt)
    with pytest.raises(ValueError, match=f"pred_vertices: {F - 1} frames, gt_vertices has {F}"):
        ssme_of(gt, triangles, pred=gt[1:])
    with pytest.raises(ValueError, match=re.escape("gt_triangles: expected an array of shape "
                                                   "(T, 3)")):
        ssme_of(gt, triangles[:, :2])
    with pytest.raises(TypeError, match="gt_triangles: expected integer vertex indices"):
        ssme_of(gt, triangles.astype(float))
    bad = triangles.copy()
    bad[3, 1] = 25
    with pytest.raises(ValueError, match="pred_triangles: triangle 3 has vertex index 25, "
                                         r"outside 0\.\.24 \(the mesh has 25 vertices\)"):
        ssme_of(gt, triangles, pred_triangles=bad)
    bad[3, 1] = -1
    with pytest.raises(ValueError, match="triangle 3 has vertex index -1"):
        ssme_of(gt, triangles, pred_triangles=bad)
    with pytest.raises(ValueError, match=re.escape(f"pred_present: expected shape ({F},)")):
        ssme_of(gt, triangles, pred_present=[True])
    with pytest.raises(ValueError, match="windows: must be >= 1, got 0"):
        ssme.compute_ssme(gt, triangles, camera(), gt, triangles, camera(), windows=0)
    with pytest.raises(ValueError, match="error_map_frames: frame 12 is beyond the last frame"):
        ssme_of(gt, triangles, error_map_frames=[F])


def test_cameras_and_regions(plane):
    gt, triangles = plane
    with pytest.raises(ValueError, match="gt_camera: image_size=.W, H. is required"):
        ssme.compute_ssme(gt, triangles, ssme.PinholeCamera(K=camera().K), gt, triangles,
                          camera())
    with pytest.raises(TypeError, match="pred_camera: expected an ssme.PinholeCamera"):
        ssme.compute_ssme(gt, triangles, camera(), gt, triangles, "camera")
    with pytest.raises(ValueError, match=r"pred_camera: expected one camera or one per frame "
                                         rf"\({F}\), got 2"):
        ssme.compute_ssme(gt, triangles, camera(), gt, triangles, [camera(), camera()])
    with pytest.raises(ssme.InputError, match=re.escape(
            "PinholeCamera: K has non-zero skew K[0][1] = 1")):
        ssme.PinholeCamera(K=[[100, 1, 10], [0, 100, 10], [0, 0, 1]])
    with pytest.raises(ValueError, match="PinholeCamera: R is not a rotation"):
        ssme.PinholeCamera(K=np.eye(3), R=np.diag([1, 1, -1]))
    with pytest.raises(ValueError, match="dist: expected 4, 5 or 8 coefficients"):
        ssme.PinholeCamera(K=np.eye(3), dist=[0.1, 0.2])
    with pytest.raises(ValueError, match="image_size: expected two integers"):
        ssme.PinholeCamera(K=np.eye(3), image_size=(10.5, 3))
    with pytest.raises(ssme.InputError, match="ScreenCamera: y_flip must be"):
        ssme.ScreenCamera("up", "larger-is-closer")
    with pytest.raises(ssme.InputError, match=r"ortho_crop_camera\.cam: scale s = -1 must be "
                                              "positive"):
        ssme.ortho_crop_camera([-1, 0, 0], np.eye(3))
    with pytest.raises(ssme.InputError, match=r"ortho_crop_camera\.tform: last row"):
        ssme.ortho_crop_camera([1, 0, 0], [[1, 0, 0], [0, 1, 0], [0, 1, 1]])
    with pytest.raises(ssme.InputError, match=re.escape("Topology: regions.face[0]")):
        ssme.compute_ssme(gt, triangles, camera(), gt, triangles, camera(),
                          gt_regions={"face": [-1]})
    with pytest.raises(ValueError, match="gt_regions: the topology 'synthetic_gt' has 7614 "
                                         "vertices, gt_vertices has 25"):
        ssme.compute_ssme(gt, triangles, camera(), gt, triangles, camera(),
                          gt_regions=ssme.load_topology("synthetic_gt"))


def test_bad_values_are_input_errors_naming_the_frame(plane):
    gt, triangles = plane
    broken = gt.copy()
    broken[4, 7, 1] = np.nan
    with pytest.raises(ssme.InputError, match="^GT frame 4: vertex 7 is not finite$"):
        ssme_of(broken, triangles, pred=gt)
    with pytest.raises(ssme.InputError, match="^prediction frame 4: vertex 7 is not finite"):
        ssme_of(gt, triangles, pred=broken)
    with pytest.raises(ssme.InputError, match="frame 0: the predicted topology 'pred_regions' has "
                                              "0 keypoints7 entries"):
        ssme.compute_cd(gt, triangles, gt, triangles, gt_keypoints=[0, 1, 2, 3, 4, 5, 6])


def copy_tree(source, target):
    shutil.copytree(source, target)
    return target


def test_bad_files_give_the_cli_message(tiny_data, tmp_path, ssme_eval_exe):
    """A broken file: ssme.load_gt, ssme.load_prediction and ssme.evaluate raise ssme.InputError
    with exactly the message of ssme_eval's exit 3."""
    data = copy_tree(tiny_data, tmp_path / "data")
    gt_dir, pred_dir = data / "gt", data / "pred"
    # A KRT intrinsics line with a skew.
    krt = next(gt_dir.glob("*/KRT"))
    lines = krt.read_text().splitlines()
    row = lines[1].split()
    lines[1] = " ".join([row[0], "3.5", row[2]])
    krt.write_text("\n".join(lines) + "\n")
    code, cli_message = run_cli(ssme_eval_exe, "--gt", gt_dir, "--pred", pred_dir, "--out",
                                tmp_path / "out", "--quiet")
    assert code == 3 and cli_message.startswith("ssme_eval: invalid input: ")
    message = cli_message[len("ssme_eval: invalid input: "):]
    assert str(krt) in message and "skew" in message
    with pytest.raises(ssme.InputError) as error:
        ssme.load_gt(gt_dir)
    assert str(error.value) == message
    with pytest.raises(ssme.InputError) as error:
        ssme.evaluate(gt_dir, pred_dir, tmp_path / "out_py", quiet=True)
    assert str(error.value) == message
    assert isinstance(error.value, ValueError)


def test_bad_prediction_file_gives_the_cli_message(tiny_data, tmp_path, ssme_eval_exe):
    data = copy_tree(tiny_data, tmp_path / "data")
    gt_dir, method = data / "gt", data / "pred" / "flowface_like"
    mesh = sorted(method.glob("*/meshes/*.obj"))[2]
    text = mesh.read_text().splitlines()
    vertex_line = next(i for i, line in enumerate(text) if line.startswith("v "))
    text[vertex_line] = "v 1.0 nan-ish 2.0"
    mesh.write_text("\n".join(text) + "\n")
    process = subprocess.run([str(ssme_eval_exe), "--gt", str(gt_dir), "--pred", str(method),
                              "--out", str(tmp_path / "out"), "--quiet"], capture_output=True,
                             text=True)
    assert process.returncode == 3
    # The pair fails, the other sequence's pair is evaluated (protocol 6.8): one line for the
    # failed pair, then the summary.
    failed, summary = process.stderr.strip().splitlines()
    sequence = mesh.parent.parent.name
    prefix = (f'ssme_eval: invalid input: entry flowface_like (method "FlowFace-like"), '
              f"sequence {sequence}: ")
    assert failed.startswith(prefix)
    message = failed[len(prefix):]
    assert message.startswith(f"{mesh}:{vertex_line + 1}")
    assert summary.startswith("ssme_eval: 1 of 2 pairs failed")
    gt = ssme.load_gt(gt_dir)
    with pytest.raises(ssme.InputError) as error:
        ssme.load_prediction(method, gt)
    assert str(error.value) == message
    with pytest.raises(ssme.InputError) as error:
        ssme.evaluate(gt_dir, method, tmp_path / "out_py", quiet=True)
    assert str(error.value).splitlines() == [summary[len("ssme_eval: "):].replace(
        str(tmp_path / "out"), str(tmp_path / "out_py")), failed[len("ssme_eval: invalid input: "):]]
    with pytest.raises(ValueError, match="no smoothed entry"):
        ssme.load_prediction(method, gt, smoothed=True)
    with pytest.raises(ssme.InputError, match="holds no complete output set"):
        ssme.read_results(tmp_path / "out")
    with pytest.raises(ssme.UsageError, match="--windows must be at least 1"):
        ssme.evaluate(gt_dir, method, tmp_path / "out_py", windows=0, quiet=True)
    with pytest.raises(ssme.UsageError, match="--shard must be i/N"):
        ssme.evaluate(gt_dir, method, tmp_path / "out_py", shard="2", quiet=True)


def test_a_subset_of_sequences(tiny_data):
    """load_gt(sequences=...) loads only those; load_prediction follows the loaded GT."""
    everything = ssme.load_gt(tiny_data / "gt", sequences=None)
    assert len(everything.sequences) == 2
    second = everything.sequences[1]
    gt = ssme.load_gt(tiny_data / "gt", sequences=[second.id])
    assert [(s.index, s.id) for s in gt.sequences] == [(1, second.id)]
    assert gt.sequence(second.id).vertices.tobytes() == second.vertices.tobytes()
    assert ssme.load_gt(tiny_data / "gt", sequences=[]).sequences == []
    pred = ssme.load_prediction(tiny_data / "pred" / "3ddfa_like", gt)
    assert [s.id for s in pred.sequences] == [second.id]
    assert pred.sequences[0].vertices.shape[0] == len(second.frames)
    with pytest.raises(ssme.InputError, match='benchmark.json: no sequence "nope"'):
        ssme.load_gt(tiny_data / "gt", sequences=["nope"])
    with pytest.raises(KeyError):
        gt.sequence("nope")

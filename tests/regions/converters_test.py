#!/usr/bin/env python3
"""ctest driver for regions/flame_masks_to_json.py and regions/landmark_embedding_to_json.py.

    converters_test.py --scripts <repo>/regions --validate <build>/regions/validate_topology

Builds synthetic stand-ins for the files users have (never real FLAME data, whose licence forbids
redistribution) in a temporary folder:
  - head.obj: a 16 x 16 grid (256 vertices, 450 triangles) standing in for DECA's head_template.obj;
  - FLAME_masks.pkl: a dict of numpy integer arrays with FLAME's mask names, written as a Python 2
    pickle would be (protocol 2, array bytes as 8-bit strings), so that it only loads with
    encoding="latin1", as upstream loads it;
  - landmark_embedding.npy: np.save of a dict with DECA's keys: static_lmk_faces_idx (51),
    static_lmk_bary_coords (51 x 3), dynamic_lmk_faces_idx / dynamic_lmk_bary_coords (torch
    tensors in DECA's file: here pickled as references to torch._utils so that loading them needs
    torch, which is not installed), full_lmk_faces_idx (1 x 68), full_lmk_bary_coords (1 x 68 x 3);
    every landmark on its own triangle, so an index mix-up cannot go unnoticed.
Then checks the JSON the converters write (region vertex ids, keypoints7 = iBUG 36, 39, 42, 45,
33, 48, 54 as triangle + barycentric weights) and that validate_topology accepts it against the
mesh with no error and no warning; that the 51-point static embeddings (DECA's static_* entries and
FLAME's own flame_static_embedding.pkl, pickled Python 2 style, entry i = iBUG 17 + i) give the
same keypoints7. Also checks the error messages for a mask id out of range and an embedding
without the keys asked for. Exit 77 (ctest SKIP_RETURN_CODE) if numpy is missing.
"""
import argparse
import io
import json
import os
import pickle
import shutil
import sys
import tempfile
import types

try:
    import numpy as np
except ImportError:
    print("numpy is not installed for", sys.executable, "(apt-get install python3-numpy): skipped")
    sys.exit(77)

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from converter_checks import check, failures, run  # noqa: E402

N = 16  # grid side
NOW_IBUG = [36, 39, 42, 45, 33, 48, 54]


def grid_mesh():
    """Vertices (x, y up, z) over [-80, 80]^2 mm and two triangles per cell, cell-major."""
    vertices = []
    for j in range(N):
        for i in range(N):
            x, y = -80 + 160.0 * i / (N - 1), 80 - 160.0 * j / (N - 1)
            vertices.append((x, y, 0.001 * (x * x + y * y)))
    faces = []
    for j in range(N - 1):
        for i in range(N - 1):
            a, b, c, d = j * N + i, j * N + i + 1, (j + 1) * N + i + 1, (j + 1) * N + i
            faces.append((a, b, c))
            faces.append((a, c, d))
    return vertices, faces


def cell_triangle(x, y):
    """Index of the first triangle of the grid cell holding (x, y)."""
    i = min(int((x + 80) / (160.0 / (N - 1))), N - 2)
    j = min(int((80 - y) / (160.0 / (N - 1))), N - 2)
    return 2 * (j * (N - 1) + i)


class Py2StylePickler(pickle._Pickler):
    """Writes bytes as Python 2 strings (BINSTRING): readable in Python 3 only with latin1."""

    dispatch = pickle._Pickler.dispatch.copy()

    def save_bytes_py2(self, obj):
        if len(obj) < 256:
            self.write(pickle.SHORT_BINSTRING + bytes([len(obj)]) + obj)
        else:
            self.write(pickle.BINSTRING + len(obj).to_bytes(4, "little") + obj)
        self.memoize(obj)

    dispatch[bytes] = save_bytes_py2


def install_fake_torch():
    """Modules torch / torch._utils with a tensor rebuild function, so that pickle references
    them by name; the converter's process has no such module."""
    torch = types.ModuleType("torch")
    utils = types.ModuleType("torch._utils")

    def _rebuild_tensor_v2(*args):
        return args

    _rebuild_tensor_v2.__module__ = "torch._utils"
    _rebuild_tensor_v2.__qualname__ = "_rebuild_tensor_v2"
    utils._rebuild_tensor_v2 = _rebuild_tensor_v2
    torch._utils = utils
    sys.modules["torch"] = torch
    sys.modules["torch._utils"] = utils

    class FakeTensor:
        def __init__(self, array):
            self.array = array

        def __reduce__(self):
            return (_rebuild_tensor_v2, (self.array.tobytes(), self.array.shape, str(self.array.dtype)))

    return FakeTensor


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scripts", required=True, help="the repository's regions/ folder")
    parser.add_argument("--validate", required=True, help="the validate_topology executable")
    args = parser.parse_args()
    masks_script = os.path.join(args.scripts, "flame_masks_to_json.py")
    lmk_script = os.path.join(args.scripts, "landmark_embedding_to_json.py")
    vertices, faces = grid_mesh()
    nv = len(vertices)
    work = tempfile.mkdtemp(prefix="ssme_regions_converters_")
    head = os.path.join(work, "head.obj")
    with open(head, "w") as f:
        for v in vertices:
            f.write("v {:.6f} {:.6f} {:.6f}\n".format(*v))
        for t in faces:
            f.write("f {} {} {}\n".format(*(k + 1 for k in t)))

    # --- FLAME_masks.pkl ---
    rng = np.random.default_rng(5)

    def ids(count, dtype):
        return np.sort(rng.choice(nv, size=count, replace=False)).astype(dtype)

    masks = {
        "eye_region": ids(30, np.int64), "neck": ids(40, np.int64),
        "left_eyeball": ids(12, np.uint32), "right_eyeball": ids(12, np.uint32),
        "right_ear": ids(15, np.int64), "right_eye_region": ids(20, np.int64),
        "forehead": ids(30, np.int64), "lips": ids(25, np.int64), "nose": ids(22, np.int64),
        "scalp": ids(50, np.int64), "boundary": ids(35, np.int64), "face": ids(200, np.int64),
        "left_ear": ids(15, np.int64), "left_eye_region": ids(20, np.int64),
    }
    masks["face"][-1] = 200  # a byte >= 0x80 in the array data: only latin1 decodes it
    masks["face"] = np.unique(masks["face"])
    masks_path = os.path.join(work, "FLAME_masks.pkl")
    buffer = io.BytesIO()
    Py2StylePickler(buffer, protocol=2).dump(masks)
    with open(masks_path, "wb") as f:
        f.write(buffer.getvalue())
    try:  # the file really needs latin1 (as upstream's pickle.load(f, encoding='latin1'))
        pickle.loads(buffer.getvalue())
        check(False, "the synthetic FLAME_masks.pkl loads without latin1: not Python 2 style")
    except (UnicodeDecodeError, ValueError, TypeError):
        pass
    check(sorted(pickle.loads(buffer.getvalue(), encoding="latin1")["face"].tolist()) ==
          masks["face"].tolist(), "latin1 round trip of the synthetic masks")

    flame_json = os.path.join(work, "flame.json")
    run([sys.executable, masks_script, masks_path, "-o", flame_json, "--num-vertices", str(nv),
         "--name", "synthetic_flame"])
    with open(flame_json) as f:
        descriptor = json.load(f)
    expected = {
        "face": set(masks["face"].tolist()),
        "eyes": set().union(*(set(masks[k].tolist()) for k in (
            "left_eye_region", "right_eye_region", "eye_region", "left_eyeball", "right_eyeball"))),
        "nose": set(masks["nose"].tolist()),
        "mouth": set(masks["lips"].tolist()),
        "ears": set(masks["left_ear"].tolist()) | set(masks["right_ear"].tolist()),
    }
    check(descriptor.get("num_vertices") == nv, "num_vertices")
    check(descriptor.get("name") == "synthetic_flame", "name")
    check(list(descriptor.get("regions", {})) == ["face", "eyes", "nose", "mouth", "ears"],
          f"region names and order: {list(descriptor.get('regions', {}))}")
    for region, want in expected.items():
        got = descriptor["regions"].get(region)
        check(got == sorted(want), f"region {region}: {len(got or [])} ids, want {len(want)}")
    check(all(isinstance(v, int) for v in descriptor["regions"]["eyes"]), "ids are JSON integers")

    # --- landmark_embedding.npy ---
    FakeTensor = install_fake_torch()
    # 68 landmarks on 68 distinct triangles; the NoW seven at face-like positions (y up).
    now_xy = {36: (-45, 30), 39: (-15, 30), 42: (15, 30), 45: (45, 30), 33: (0, -5),
              48: (-25, -35), 54: (25, -35)}
    used = {cell_triangle(*xy) for xy in now_xy.values()}
    free = [t for t in range(len(faces)) if t not in used]
    full_faces = np.zeros(68, dtype=np.int64)
    for k in range(68):
        full_faces[k] = cell_triangle(*now_xy[k]) + (k % 2) if k in now_xy else free[3 * k]
    full_bary = rng.dirichlet([2.0, 2.0, 2.0], size=68).astype(np.float32)
    embedding = {
        "static_lmk_faces_idx": full_faces[17:].copy(),
        "static_lmk_bary_coords": full_bary[17:].copy(),
        "dynamic_lmk_faces_idx": FakeTensor(np.zeros((79, 17), dtype=np.int64)),
        "dynamic_lmk_bary_coords": FakeTensor(np.zeros((79, 17, 3), dtype=np.float32)),
        "full_lmk_faces_idx": full_faces[None, :],
        "full_lmk_bary_coords": full_bary[None, :, :],
    }
    lmk_path = os.path.join(work, "landmark_embedding.npy")
    np.save(lmk_path, embedding, allow_pickle=True)
    # Like DECA's file, it does not load with numpy alone (its torch tensors need torch).
    probe = run([sys.executable, "-c", "import sys, numpy; numpy.load(sys.argv[1], "
                 "allow_pickle=True, encoding='latin1')", lmk_path], expect_ok=False)
    check(probe.returncode != 0 and "torch" in probe.stderr,
          f"the synthetic embedding should need torch: {probe.stderr.strip()[-200:]}")
    run([sys.executable, lmk_script, lmk_path, "--faces", head, "--into", flame_json, "-o",
         flame_json, "--num-vertices", str(nv)])
    with open(flame_json) as f:
        descriptor = json.load(f)
    kp = descriptor.get("keypoints7", [])
    check(len(kp) == 7, f"7 keypoints, found {len(kp)}")
    for k, ibug in enumerate(NOW_IBUG[:len(kp)]):
        triangle = list(faces[full_faces[ibug]])
        check(kp[k].get("triangle") == triangle,
              f"keypoint {k} (iBUG {ibug}): triangle {kp[k].get('triangle')}, want {triangle}")
        bary = kp[k].get("bary", [])
        check(len(bary) == 3 and max(abs(a - float(b)) for a, b in zip(bary, full_bary[ibug])) < 1e-6
              and abs(sum(bary) - 1) < 1e-12, f"keypoint {k} (iBUG {ibug}): bary {bary}")
    check(sorted(descriptor["regions"]["face"]) == sorted(expected["face"]),
          "--into keeps the regions")

    # --- validate_topology accepts the merged descriptor against the mesh ---
    result = run([args.validate, flame_json, "--mesh", head])
    check("0 error(s), 0 warning(s)" in result.stdout,
          f"validate_topology: {result.stdout.strip().splitlines()[-1:]}")
    check("7 keypoints" in result.stdout, "validate_topology sees 7 keypoints")

    # --- error messages ---
    bad = dict(masks)
    bad["nose"] = np.array([3, nv + 4], dtype=np.int64)
    bad_path = os.path.join(work, "bad_masks.pkl")
    with open(bad_path, "wb") as f:
        pickle.dump(bad, f, protocol=2)
    result = run([sys.executable, masks_script, bad_path, "-o", os.path.join(work, "x.json"),
                  "--num-vertices", str(nv)], expect_ok=False)
    check(result.returncode != 0 and "'nose'" in result.stderr and str(nv + 4) in result.stderr,
          f"mask id out of range: {result.returncode} {result.stderr.strip()}")
    # --- the 51-point static embeddings (entry i = iBUG 17 + i) give the same keypoints7 ---
    full_keypoints = descriptor["keypoints7"]
    no_full = {k: v for k, v in embedding.items() if not k.startswith("full_")}
    no_full_path = os.path.join(work, "no_full.npy")
    np.save(no_full_path, no_full, allow_pickle=True)
    flame_static_path = os.path.join(work, "flame_static_embedding.pkl")
    buffer = io.BytesIO()  # FLAME's own file: a Python 2 pickle of numpy arrays
    Py2StylePickler(buffer, protocol=2).dump({
        "lmk_face_idx": full_faces[17:].astype(np.uint32),
        "lmk_b_coords": full_bary[17:].astype(np.float64)})
    with open(flame_static_path, "wb") as f:
        f.write(buffer.getvalue())
    for label, path in (("DECA static_*", no_full_path), ("FLAME static", flame_static_path)):
        static_json = os.path.join(work, "static.json")
        result = run([sys.executable, lmk_script, path, "--faces", head, "-o", static_json,
                      "--num-vertices", str(nv)])
        check("51-point" in result.stdout, f"{label}: {result.stdout.strip()}")
        if result.returncode == 0:
            with open(static_json) as f:
                static = json.load(f)
            same = [a["triangle"] == b["triangle"] and
                    max(abs(x - y) for x, y in zip(a["bary"], b["bary"])) < 1e-6
                    for a, b in zip(static["keypoints7"], full_keypoints)]
            check(len(same) == 7 and all(same), f"{label}: keypoints7 differ from the full "
                  f"embedding's at {[k for k, ok in enumerate(same) if not ok]}")
            check_static = run([args.validate, static_json, "--mesh", head])
            check("0 error(s)" in check_static.stdout, f"{label}: {check_static.stdout.strip()}")
    # DECA's file holds both: auto takes the full one, --landmarks static the static one.
    result = run([sys.executable, lmk_script, lmk_path, "--faces", head, "-o",
                  os.path.join(work, "s.json"), "--num-vertices", str(nv), "--landmarks",
                  "static"])
    check("'static_lmk_faces_idx'" in result.stdout, f"--landmarks static: {result.stdout}")
    result = run([sys.executable, lmk_script, no_full_path, "--faces", head, "-o",
                  os.path.join(work, "y.json"), "--num-vertices", str(nv), "--landmarks", "full"],
                 expect_ok=False)
    check(result.returncode != 0 and "full_lmk_faces_idx" in result.stderr and
          "static_lmk_faces_idx" in result.stderr,
          f"--landmarks full without full_* keys: {result.returncode} {result.stderr.strip()}")
    only_dynamic = {k: v for k, v in no_full.items() if k.startswith("dynamic_")}
    only_dynamic_path = os.path.join(work, "only_dynamic.npy")
    np.save(only_dynamic_path, only_dynamic, allow_pickle=True)
    result = run([sys.executable, lmk_script, only_dynamic_path, "--faces", head, "-o",
                  os.path.join(work, "z.json"), "--num-vertices", str(nv)], expect_ok=False)
    check(result.returncode != 0 and all(k in result.stderr for k in (
        "'full_lmk_faces_idx'", "'static_lmk_faces_idx'", "'lmk_face_idx'")),
          f"embedding without landmark keys: {result.returncode} {result.stderr.strip()}")

    if failures:
        print(f"{len(failures)} failure(s); files kept in {work}")
        return 1
    shutil.rmtree(work)
    print("all converter checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""ctest driver for regions/tddfa_to_json.py, deep3d_to_json.py and prnet_to_json.py.

    baseline_converters_test.py --case tddfa|deep3d|prnet|demo --scripts <repo>/regions
        --bin <build>/bin --work DIR

Each converter case builds, in a scratch folder, the files the method publishes with their
upstream structure (never the real files: they hold BFM data), on a BFM-like face: the first
frame of the HRN-like tracker of `ssme_synth --size tiny` (468 vertices, 880 triangles, the
synthetic_bfm_like topology, posed, in decimetres). The 68 iBUG landmarks are 68 distinct
vertices, the NoW seven (iBUG 36, 39, 42, 45, 33, 48, 54) at the synthetic topology's keypoint
vertices, the other 61 drawn at random, so that an index mix-up cannot go unnoticed:
  tddfa   configs/bfm_noneck_v3.pkl (dict: 'u' (3N, 1) float32, 'w_shp' (3N, 40), 'w_exp' (3N, 10),
          'tri' the model's own triangles, which 3DDFA-V2 does not use for this file,
          'keypoints' 204 = (3v, 3v+1, 3v+2) per landmark) and configs/tri.pkl ((3, M) int32);
  deep3d  BFM_model_front.mat (scipy.io.savemat, as util/load_mats.py writes it: 'meanshape'
          1 x 3N, 'tri' F x 3 and 'keypoints' 1 x 68 1-based float32 as in facemodel_info.mat,
          plus 'meantex', 'idBase', 'exBase', 'point_buf', 'frontmask2_idx', 'skinmask');
  prnet   Data/uv-data/: face_ind.txt (each vertex on its own pixel of the 256 x 256 position map,
          listed in ascending pixel order as PRNet's file is, so PRNet's vertex order is a
          permutation of the mesh's), triangles.txt, uv_kpt_ind.txt (2 x 68, row 0 u, row 1 v),
          canonical_vertices.npy (image axes: y down, the mirror image of the face), all written
          with numpy.savetxt / numpy.save as PRNet's are.
It converts them (the regions by `ssme_topology transfer`), checks the descriptor's vertex count,
triangles and keypoints7 against the construction, its regions against the shipped
synthetic_bfm_like labels (intersection over union), and that validate_topology reports no error
against a mesh of that topology; then the converter's message for a broken file.

The demo case converts the three files of the HRN-like face in the trackers' own vertex order and
evaluates the synthetic 3DDFA-like, PRNet-like and HRN-like trackers (`ssme_eval`, tiny set) once
with the shipped synthetic_bfm_like descriptor and once with the converted one: every SSME and
CD value must be the same (a prediction topology's regions only declare what it models, its
keypoints7 align the CD; protocol 5.14), and not null.

Exit 77 (ctest SKIP_RETURN_CODE) if numpy, or for deep3d and demo scipy, is missing.
"""
import argparse
import glob
import json
import os
import pickle
import shutil
import sys

try:
    import numpy as np
except ImportError:
    print("numpy is not installed for", sys.executable, "(apt-get install python3-numpy): skipped")
    sys.exit(77)

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from converter_checks import check, failures, run  # noqa: E402

NOW_IBUG = [36, 39, 42, 45, 33, 48, 54]


def read_obj(path):
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("f "):
                faces.append([int(t.split("/")[0]) - 1 for t in line.split()[1:4]])
    return np.array(vertices), np.array(faces, dtype=np.int64)


def write_obj(path, vertices, faces):
    with open(path, "w") as f:
        f.writelines("v {:.9g} {:.9g} {:.9g}\n".format(*v) for v in vertices)
        f.writelines("f {} {} {}\n".format(*(k + 1 for k in t)) for t in faces)


class Face:
    """The BFM-like face and its 68 landmarks: the rest shape of the synthetic_bfm_like topology
    (the first 468 vertices of `ssme_topology reference`, the synthetic GT face, whose vertex ids
    the BFM-like topology shares; mm, x to the subject's left, y up) with the triangles of the
    synthetic BFM-like trackers' meshes (the HRN-like one's first frame)."""

    def __init__(self, synth, reference, shipped):
        meshes = os.path.join(synth, "pred", "hrn_like", "*", "meshes", "*.obj")
        tracked, self.triangles = read_obj(sorted(glob.glob(meshes))[0])
        self.vertices = read_obj(reference)[0][:len(tracked)]
        self.shipped = shipped
        self.now = [k["vertex"] for k in shipped["keypoints7"]]
        rng = np.random.default_rng(7)
        others = [v for v in rng.permutation(len(self.vertices)) if v not in self.now]
        self.landmarks = np.zeros(68, dtype=np.int64)
        free = iter(others)
        for k in range(68):
            self.landmarks[k] = self.now[NOW_IBUG.index(k)] if k in NOW_IBUG else next(free)


def write_tddfa(face, folder):
    """configs/bfm_noneck_v3.pkl and configs/tri.pkl of 3DDFA-V2 for `face`."""
    os.makedirs(folder, exist_ok=True)
    n = len(face.vertices)
    rng = np.random.default_rng(3)
    u = (face.vertices * 1e3).astype(np.float32).reshape(-1, 1)  # micrometres, as BFM's
    keypoints = (3 * face.landmarks[:, None] + np.arange(3)[None, :]).reshape(-1)
    model = {"u": u, "w_shp": rng.normal(size=(3 * n, 40)).astype(np.float32),
             "w_exp": rng.normal(size=(3 * n, 10)).astype(np.float32),
             "tri": face.triangles[::-1, ::-1].T.astype(np.int32) + 1,  # not the meshes' triangles
             "keypoints": keypoints.astype(np.int64)}
    with open(os.path.join(folder, "bfm_noneck_v3.pkl"), "wb") as f:
        pickle.dump(model, f)
    with open(os.path.join(folder, "tri.pkl"), "wb") as f:
        pickle.dump(face.triangles.T.astype(np.int32).copy(), f)  # (3, M), as 3DDFA-V2's
    return model


def write_deep3d(face, path, savemat):
    n = len(face.vertices)
    rng = np.random.default_rng(4)
    savemat(path, {
        "meanshape": (face.vertices / 100).reshape(1, -1),  # decimetres (load_mats.py)
        "meantex": rng.uniform(0, 255, size=(1, 3 * n)),
        "idBase": rng.normal(size=(3 * n, 80)).astype(np.float32),
        "exBase": rng.normal(size=(3 * n, 64)).astype(np.float32),
        "tri": (face.triangles + 1).astype(np.float32),
        "point_buf": rng.integers(1, len(face.triangles) + 1, size=(n, 8)).astype(np.float32),
        "keypoints": (face.landmarks + 1).astype(np.float32).reshape(1, 68),
        "frontmask2_idx": (np.arange(n) + 1).astype(np.float32).reshape(-1, 1),
        "skinmask": np.ones((1, n), dtype=np.float32)})


def write_prnet(face, folder, sort_pixels):
    """PRNet's Data/uv-data for `face`; returns PRNet's vertex order (PRNet vertex i is face
    vertex order[i])."""
    os.makedirs(folder, exist_ok=True)
    n = len(face.vertices)
    rng = np.random.default_rng(5)
    pixels = rng.choice(256 * 256, size=n, replace=False)
    order = np.argsort(pixels) if sort_pixels else np.arange(n)
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n)  # face vertex -> PRNet vertex
    np.savetxt(os.path.join(folder, "face_ind.txt"), pixels[order])
    np.savetxt(os.path.join(folder, "triangles.txt"), position[face.triangles])
    landmark_pixels = pixels[face.landmarks]
    np.savetxt(os.path.join(folder, "uv_kpt_ind.txt"),
               np.stack([landmark_pixels % 256, landmark_pixels // 256]))
    image_axes = face.vertices[order] * np.array([1.0, -1.0, 1.0]) + [0, 260, 100]  # y down
    np.save(os.path.join(folder, "canonical_vertices.npy"), image_axes)
    return order


def iou(a, b):
    a, b = set(a), set(b)
    return len(a & b) / len(a | b) if a | b else 1.0


def check_descriptor(path, face, order, validate, work, label):
    """The converted descriptor against the construction (PRNet vertex i = face vertex
    order[i]) and through validate_topology."""
    if not check(os.path.exists(path), f"{label}: {path} not written"):
        return None
    with open(path) as f:
        d = json.load(f)
    n = len(face.vertices)
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n)
    check(d.get("num_vertices") == n, f"{label}: num_vertices {d.get('num_vertices')}, want {n}")
    want_kp = [int(position[v]) for v in face.now]
    got_kp = [k.get("vertex") for k in d.get("keypoints7", [])]
    check(got_kp == want_kp, f"{label}: keypoints7 {got_kp}, want {want_kp}")
    check(d.get("triangles") == position[face.triangles].tolist(),
          f"{label}: triangles differ from the mesh's")
    names = list(d.get("regions", {}))
    check(names == ["face", "eyes", "nose", "mouth"],
          f"{label}: regions {names}, want face, eyes, nose, mouth (the BFM-like face has no ears)")
    # The transfer onto the rest shape reproduces the shipped labels exactly (as on the
    # synthetic BFM-like topology in regions_transfer_test).
    for region in names:
        got = [int(order[v]) for v in d["regions"][region]]
        value = iou(got, face.shipped["regions"][region])
        print(f"{label}: {region} IoU with synthetic_bfm_like {value:.3f}")
        check(value == 1.0, f"{label}: {region} IoU {value:.3f}, want 1")
    mesh = os.path.join(work, f"{label}_mesh.obj")
    write_obj(mesh, face.vertices[order], position[face.triangles])
    result = run([validate, path, "--mesh", mesh])
    summary = (result.stdout.strip().splitlines() or [""])[-1]
    print(f"{label}: validate_topology: {summary}")
    check("0 error(s)" in summary, f"{label}: validate_topology: {result.stdout.strip()}")
    warnings = [l for l in result.stdout.splitlines() if l.startswith("warning")]
    check(all("ears" in l for l in warnings), f"{label}: unexpected warnings {warnings}")
    return d


def converter(args, name):
    return [sys.executable, os.path.join(args.scripts, name)]


def expect_failure(command, words, label):
    result = run(command, expect_ok=False)
    check(result.returncode != 0 and all(w in result.stderr for w in words),
          f"{label}: exit {result.returncode}, stderr {result.stderr.strip()!r} should name "
          f"{words}")


def case_tddfa(args, face, work, topology, validate):
    folder = os.path.join(work, "configs")
    model = write_tddfa(face, folder)
    pkl, tri = os.path.join(folder, "bfm_noneck_v3.pkl"), os.path.join(folder, "tri.pkl")
    out = os.path.join(work, "tddfa.json")
    run(converter(args, "tddfa_to_json.py") + [pkl, "--tri", tri, "-o", out,
                                               "--ssme-topology", topology])
    check_descriptor(out, face, np.arange(len(face.vertices)), validate, work, "tddfa")
    # bfm_noneck_v3.pkl's own 'tri' is not what 3DDFA-V2 meshes use.
    expect_failure(converter(args, "tddfa_to_json.py") + [pkl, "-o", out, "--no-regions"],
                   ["bfm_noneck_v3.pkl", "tri.pkl"], "tddfa without --tri")
    broken = dict(model)
    broken["keypoints"] = model["keypoints"].copy()
    broken["keypoints"][3 * 36 + 1] += 3  # landmark 36's y index points at another vertex
    broken_path = os.path.join(work, "broken.pkl")
    with open(broken_path, "wb") as f:
        pickle.dump(broken, f)
    expect_failure(converter(args, "tddfa_to_json.py") +
                   [broken_path, "--tri", tri, "-o", out, "--no-regions"],
                   ["broken.pkl", "'keypoints'", "108..110"], "tddfa keypoints not triples")


def case_deep3d(args, face, work, topology, validate, savemat):
    mat = os.path.join(work, "BFM_model_front.mat")
    write_deep3d(face, mat, savemat)
    out = os.path.join(work, "deep3d.json")
    run(converter(args, "deep3d_to_json.py") + [mat, "-o", out, "--ssme-topology", topology])
    check_descriptor(out, face, np.arange(len(face.vertices)), validate, work, "deep3d")
    # 0-based triangles (not MATLAB's) are refused, naming the file and the key.
    zero_based = os.path.join(work, "zero_based.mat")
    savemat(zero_based, {"meanshape": (face.vertices / 100).reshape(1, -1),
                         "tri": face.triangles.astype(np.float32),
                         "keypoints": (face.landmarks + 1).astype(np.float32).reshape(1, 68)})
    expect_failure(converter(args, "deep3d_to_json.py") + [zero_based, "-o", out],
                   ["zero_based.mat", "'tri'", "start at 1"], "deep3d 0-based tri")


def case_prnet(args, face, work, topology, validate):
    folder = os.path.join(work, "uv-data")
    order = write_prnet(face, folder, sort_pixels=True)
    out = os.path.join(work, "prnet.json")
    result = run(converter(args, "prnet_to_json.py") + [folder, "-o", out,
                                                        "--ssme-topology", topology])
    check("mirror image" in result.stdout, "prnet: image-axis canonical vertices not mirrored")
    check_descriptor(out, face, order, validate, work, "prnet")
    # u and v swapped in uv_kpt_ind.txt: the landmark pixels are not face pixels.
    kpt = np.loadtxt(os.path.join(folder, "uv_kpt_ind.txt"))
    np.savetxt(os.path.join(folder, "uv_kpt_ind.txt"), kpt[::-1])
    expect_failure(converter(args, "prnet_to_json.py") + [folder, "-o", out, "--no-regions"],
                   ["uv_kpt_ind.txt", "is not a pixel of", "face_ind.txt"], "prnet u/v swapped")
    # The shipped descriptor made from PRNet's own files (regions/prnet.NOTICE): one vertex per
    # line of face_ind.txt, the five regions, and no complaint from validate_topology.
    shipped = os.path.join(args.scripts, "prnet.json")
    with open(shipped) as f:
        d = json.load(f)
    check(d["num_vertices"] == 43867, f"prnet.json: {d['num_vertices']} vertices")
    check(list(d["regions"]) == ["face", "eyes", "nose", "mouth", "ears"],
          f"prnet.json: regions {list(d['regions'])}")
    check(len({k.get("vertex") for k in d["keypoints7"]} - {None}) == 7,
          "prnet.json: keypoints7 are not 7 distinct vertices")
    result = run([validate, shipped])
    check("0 error(s), 0 warning(s)" in result.stdout, f"prnet.json: {result.stdout.strip()}")


def case_demo(args, face, work, synth, topology, savemat):
    """Evaluates the BFM-like trackers with the shipped and with the converted descriptors."""
    pred = os.path.join(work, "pred")
    converted = {}
    tddfa = os.path.join(work, "configs")
    write_tddfa(face, tddfa)
    converted["3ddfa_like"] = (converter(args, "tddfa_to_json.py") + [
        os.path.join(tddfa, "bfm_noneck_v3.pkl"), "--tri", os.path.join(tddfa, "tri.pkl")])
    write_prnet(face, os.path.join(work, "uv-data"), sort_pixels=False)
    converted["prnet_like"] = converter(args, "prnet_to_json.py") + [os.path.join(work, "uv-data")]
    write_deep3d(face, os.path.join(work, "BFM_model_front.mat"), savemat)
    converted["hrn_like"] = (converter(args, "deep3d_to_json.py") +
                             [os.path.join(work, "BFM_model_front.mat")])
    for tracker, command in converted.items():
        shipped_dir = os.path.join(pred, tracker)
        shutil.copytree(os.path.join(synth, "pred", tracker), shipped_dir)
        with open(os.path.join(shipped_dir, "method.json")) as f:
            method = json.load(f)
        check(method["topology"] == "synthetic_bfm_like", f"{tracker}: {method['topology']}")
        method["options"].pop("temporal_sigma", None)  # one entry per method is enough here
        with open(os.path.join(shipped_dir, "method.json"), "w") as f:
            json.dump(method, f)
        mine = shipped_dir + "_converted"
        shutil.copytree(shipped_dir, mine)
        run(command + ["-o", os.path.join(mine, "converted.json"), "--ssme-topology", topology])
        check(os.path.exists(os.path.join(mine, "converted.json")), f"{tracker}: not converted")
        method["name"] += " (converted descriptor)"
        method["topology"] = "converted.json"
        with open(os.path.join(mine, "method.json"), "w") as f:
            json.dump(method, f)
    out = os.path.join(work, "out")
    run([os.path.join(args.bin, "ssme_eval"), "--gt", os.path.join(synth, "gt"), "--pred", pred,
         "--out", out, "--stride", "2", "--windows", "6", "--cd-every", "4", "--quiet"])
    for tracker in converted:
        results = []
        for entry in (tracker, tracker + "_converted"):
            path = os.path.join(out, "results", entry + ".json")
            if not check(os.path.exists(path), f"{path} not written"):
                return
            with open(path) as f:
                results.append(json.load(f))
        shipped, mine = results
        for region in ("face", "eyes", "nose", "mouth"):
            a, b = shipped["summary"][region], mine["summary"][region]
            check(a["ssme"] is not None and a["cd"]["mean"] is not None,
                  f"{tracker} {region}: null with the shipped descriptor")
            check((a["ssme"], a["ssme_h"], a["coverage"], a["cd"]) ==
                  (b["ssme"], b["ssme_h"], b["coverage"], b["cd"]),
                  f"{tracker} {region}: SSME {a['ssme']} vs {b['ssme']}, CD {a['cd']['mean']} vs "
                  f"{b['cd']['mean']}")
        print(f"{tracker}: face SSME-bar {mine['summary']['face']['ssme']:.4f} px, CD "
              f"{mine['summary']['face']['cd']['mean']:.4f} mm with either descriptor")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--case", required=True, choices=["tddfa", "deep3d", "prnet", "demo"])
    parser.add_argument("--scripts", required=True, help="the repository's regions/ folder")
    parser.add_argument("--bin", required=True, help="the folder of ssme_synth, ssme_topology, "
                                                     "validate_topology and ssme_eval")
    parser.add_argument("--work", required=True, help="scratch folder (emptied first)")
    args = parser.parse_args()
    savemat = None
    if args.case in ("deep3d", "demo"):
        try:
            from scipy.io import savemat
        except ImportError:
            print("scipy is not installed for", sys.executable,
                  "(apt-get install python3-scipy): skipped")
            return 77
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    synth = os.path.join(args.work, "synth")
    run([os.path.join(args.bin, "ssme_synth"), "--size", "tiny", "--out", synth])
    reference = os.path.join(args.work, "reference.obj")
    run([os.path.join(args.bin, "ssme_topology"), "reference", "--out", reference])
    with open(os.path.join(args.scripts, "synthetic_bfm_like.json")) as f:
        face = Face(synth, reference, json.load(f))
    topology = os.path.join(args.bin, "ssme_topology")
    validate = os.path.join(args.bin, "validate_topology")
    if args.case == "tddfa":
        case_tddfa(args, face, args.work, topology, validate)
    elif args.case == "deep3d":
        case_deep3d(args, face, args.work, topology, validate, savemat)
    elif args.case == "prnet":
        case_prnet(args, face, args.work, topology, validate)
    else:
        case_demo(args, face, args.work, synth, topology, savemat)
    if failures:
        print(f"{len(failures)} failure(s); files kept in {args.work}")
        return 1
    shutil.rmtree(args.work)
    print(f"all {args.case} checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())

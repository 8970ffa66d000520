#!/usr/bin/env python3
"""3DDFA-V2's BFM model file -> topology descriptor (protocol 5.14).

    python3 tddfa_to_json.py 3DDFA_V2/configs/bfm_noneck_v3.pkl --tri 3DDFA_V2/configs/tri.pkl
        -o tddfa_v2.json [--name tddfa_v2] [--ssme-topology PROGRAM] [--no-regions]
        [--mesh-out neutral.obj]

Read as 3DDFA-V2's bfm/bfm.py (BFMModel.__init__, cleardusk/3DDFA_V2 at 1b6c6760) reads them:
  bfm_noneck_v3.pkl  a pickled dict of numpy arrays; 'u' the mean shape, 3N values with vertex j
                     at u[3j:3j+3] (TDDFA.recon_vers reshapes it (3, -1, order='F'));
                     'keypoints' 204 = 68 x 3 indices into that 3N array, (3v, 3v+1, 3v+2) per
                     iBUG landmark (u[keypoints] is the sparse model), so the landmark's vertex is
                     keypoints[3k] // 3; 'tri' the triangles of the original model;
  tri.pkl            (3, M) 0-based triangles; bfm.py uses them instead of 'tri' for
                     bfm_noneck_v3.pkl ("this tri/face is re-built for bfm_noneck_v3") and
                     transposes them: every mesh 3DDFA-V2 writes has N = 38365 vertices and these
                     M = 76073 triangles.
Without --tri the pkl's own 'tri' is used, except for a file named bfm_noneck_v3.pkl, whose own
triangles 3DDFA-V2 does not use. keypoints7 are the vertices of iBUG 36, 39, 42, 45, 33, 48, 54;
the regions are transferred onto the mean shape 'u'.

bfm_noneck_v3.pkl is a modified BFM 2009 ("only for academic use", 3DDFA-V2's bfm/readme.md):
neither it nor a descriptor made from it may be redistributed. Needs numpy (the pickle stores
numpy arrays).
"""
import argparse
import os
import pickle
import sys

sys.dont_write_bytecode = True  # no __pycache__ beside the converters (source or install tree)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import converter_common as common  # noqa: E402


def load_pickle(path):
    try:
        with open(path, "rb") as f:
            return pickle.load(f, encoding="latin1")
    except OSError as e:
        common.fail(f"{path}: cannot read: {e}")
    except Exception as e:  # a truncated or foreign file
        common.fail(f"{path}: cannot unpickle: {e}")


def triangles_3xm(numpy, value, num_vertices, source):
    """A (3, M) triangle array as 3DDFA-V2 stores it (an (M, 3) one is accepted as well)."""
    array = numpy.asarray(value)
    if array.ndim != 2 or 3 not in array.shape:
        common.fail(f"{source}: triangles of shape {array.shape}, (3, M) expected")
    if array.shape[0] == 3 and array.shape[1] != 3:
        array = array.T  # bfm.py: self.tri = _to_ctype(self.tri.T)
    ids = common.integer_ids(numpy, array, source, "triangles").reshape(-1, 3)
    return common.check_triangles(numpy, ids, num_vertices, source)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="3DDFA-V2's configs/bfm_noneck_v3.pkl")
    parser.add_argument("--tri", help="3DDFA-V2's configs/tri.pkl (required for bfm_noneck_v3.pkl)")
    common.add_output_arguments(parser, "tddfa_v2")
    args = parser.parse_args()
    numpy = common.import_numpy("3DDFA-V2's pickled numpy arrays")
    model = load_pickle(args.model)
    if not isinstance(model, dict):
        common.fail(f"{args.model}: expected a pickled dict, found {type(model).__name__}")
    for key in ("u", "keypoints"):
        if key not in model:
            common.fail(f"{args.model}: no {key!r} (keys: {sorted(model)})")

    u = numpy.asarray(model["u"], dtype=float).reshape(-1)
    if u.size == 0 or u.size % 3 or not numpy.all(numpy.isfinite(u)):
        common.fail(f"{args.model}: 'u' has {u.size} values, not 3 finite values per vertex")
    num_vertices = u.size // 3
    vertices = u.reshape(-1, 3)

    flat = common.integer_ids(numpy, model["keypoints"], args.model, "'keypoints'")
    if flat.size != 204:
        common.fail(f"{args.model}: 'keypoints' has {flat.size} entries, 68 x 3 = 204 expected")
    landmarks = flat[0::3] // 3
    triples = numpy.stack([3 * landmarks, 3 * landmarks + 1, 3 * landmarks + 2], axis=1)
    if not numpy.array_equal(triples.reshape(-1), flat):
        k = int(numpy.argmax(numpy.any(triples != flat.reshape(-1, 3), axis=1)))
        common.fail(f"{args.model}: 'keypoints' entries {3 * k}..{3 * k + 2} are "
                    f"{flat[3 * k:3 * k + 3].tolist()}, not the x, y, z indices (3v, 3v+1, 3v+2) "
                    "of one vertex")
    keypoints = common.keypoints7_from_landmarks(landmarks, num_vertices, args.model)

    if args.tri:
        triangles = triangles_3xm(numpy, load_pickle(args.tri), num_vertices, args.tri)
    elif os.path.basename(args.model) == "bfm_noneck_v3.pkl":
        common.fail(f"{args.model}: 3DDFA-V2 meshes use the triangles of configs/tri.pkl with this "
                    "model (bfm/bfm.py), not its own 'tri': give --tri configs/tri.pkl")
    elif "tri" in model:
        triangles = triangles_3xm(numpy, model["tri"], num_vertices, f"{args.model} 'tri'")
    else:
        common.fail(f"{args.model}: no 'tri' and no --tri")
    common.finish(args, numpy, num_vertices, vertices, triangles, keypoints, args.model)


if __name__ == "__main__":
    main()
